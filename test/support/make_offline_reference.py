"""Record the offline engine's reference trajectories and metrics (test/data/offline_reference).

test_offline_reference.py compares every machine's runs with this record within stated
tolerances (1e-9 m, rad, ...; its docstring). Record before a change meant to keep the
trajectories (a speed-up, a restructuring), so the tests show it does; re-record only after a
deliberate change of the math, and say so in the commit:
    .venv/bin/python -m test.support.make_offline_reference
Last recorded after the per-step math became BLAS-free (fixed-order floats in kalman2 and
cottle_dkds), on an AMD EPYC (AVX2, FMA, no AVX-512); the previous record (an AVX-512 machine,
numpy's OpenBLAS in those two places) differed from it by at most 7e-15 m.
"""
from __future__ import annotations

import json
import numpy as np

from auv_bringup.analysis.metrics import compute_metrics
from auv_bringup.engine.offline import run_offline
from auv_bringup.scenario.overrides import load_scenario_with
from test.support.paths import DATA, SCENARIOS

COLUMNS = ('x_m', 'y_m', 'psi_rad', 'u_m_s', 'v_m_s', 'r_rad_s', 'rpm', 'bow_rudder_rad',
           'stern_rudder_rad', 'ref_x_m', 'ref_y_m', 'curvature_per_m', 'dkds_per_m2')
CASES = {  # name: (scenario file, --set texts, --seed)
    'V-5': ('V-5_ten_random_mines.yaml', [], None),
    'IV-4': ('IV-4_nine_mines.yaml', [], None),
    'III-3': ('III-3_sinusoid_sharp.yaml', [], None),
    'III-6': ('III-6_straight_current.yaml', [], None),
    'V-5_s3_cottle1993_150s': ('V-5_ten_random_mines.yaml',
                               ['duration_s=150', 'guidance.avoidance.mode=cottle1993'], 3),
    'V-5_s7_lags_noise': ('V-5_ten_random_mines.yaml',
                          ['duration_s=60', 'vehicle.limits.rudder_time_constant_s=0.2',
                           'vehicle.limits.rpm_time_constant_s=0.5',
                           'sonar.range_noise_std_m=0.3', 'sonar.seed=4'], 7),
    'V-1_cottle1993_euler': ('V-1_max_maneuverability.yaml', ['integrator=cottle1993'], None),
}


def record(name: str) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """The trajectory columns and metrics (timing keys dropped) of one case."""
    file, sets, seed = CASES[name]
    rec = run_offline(load_scenario_with(SCENARIOS / file, sets, seed))
    metrics = {k: v for k, v in compute_metrics(rec, wall_time_s=1.0).items()
               if k not in ('wall_time_s', 'real_time_factor')}
    return {c: np.asarray(getattr(rec, c)) for c in COLUMNS}, metrics


def main() -> None:
    DATA.mkdir(exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    metrics: dict[str, object] = {}
    for name in CASES:
        cols, m = record(name)
        arrays.update({f'{name}/{c}': v for c, v in cols.items()})
        metrics[name] = m
    np.savez_compressed(DATA / 'offline_reference.npz', **arrays)
    (DATA / 'offline_reference_metrics.json').write_text(json.dumps(metrics, indent=1) + '\n')
    print(f'wrote {DATA}/offline_reference.npz and offline_reference_metrics.json')


if __name__ == '__main__':
    main()
