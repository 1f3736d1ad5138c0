"""Multi-node runs: node processes in lockstep, namespaces, conformance, thesis figures."""
