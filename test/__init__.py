"""The test suite, laid out as the packages it tests (docs/usage.md, "Tests").

A package so that test modules are imported by their full dotted name (``test.auv_bridge.
test_bridge_node``): the subdirectories carry the product packages' names, which must not
shadow them. pytest puts the repository root first on ``sys.path``, so this package is found
before the standard library's ``test`` package.
"""
