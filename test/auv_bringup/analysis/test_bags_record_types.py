"""MissionRecord / MissionMeta: labelled, validated, immutable, built from arrays."""
from __future__ import annotations

import numpy as np
import pytest

from auv_bringup.errors import RecordError
from auv_bringup.analysis.mission_record import MissionMeta, MissionRecord, ReferenceMode

N = 4
REQUIRED = ('t_s', 'x_m', 'y_m', 'psi_rad', 'u_m_s', 'v_m_s', 'r_rad_s', 'ref_heading_rad',
            'ref_x_m', 'ref_y_m', 'ref_speed_m_s', 'curvature_per_m', 'dkds_per_m2',
            'dkds_path_per_m2', 'dkds_avoid_per_m2', 'arc_length_m', 'nearest_mine_range_m',
            'leg_index', 'waypoints_reached', 'mode', 'rpm', 'bow_rudder_rad', 'stern_rudder_rad')


def arrays(**over):
    base = {k: np.arange(N, dtype=float) * 0.5 for k in REQUIRED}
    base.update(leg_index=np.zeros(N, int), waypoints_reached=np.zeros(N, int),
                mode=np.zeros(N, int), nearest_mine_range_m=np.full(N, np.inf))
    base.update(over)
    return base


def test_optional_fields_get_documented_defaults_and_inputs_are_copied():
    src = arrays()
    rec = MissionRecord.from_arrays(src)
    assert np.isnan(rec.sigma).all() and rec.sigma.shape == (N, 3)
    assert not rec.saturated.any() and rec.saturated.dtype == bool
    np.testing.assert_array_equal(rec.detections_per_step, np.zeros(N))
    assert rec.mine_estimates_xy_m.shape == (0, 2) and rec.truth_mines_xy_m is None
    assert isinstance(rec.meta, MissionMeta) and rec.n_steps == N
    src['x_m'][0] = 99.0  # the record owns a copy ...
    assert rec.x_m[0] == 0.0
    with pytest.raises(ValueError):
        rec.x_m[0] = 1.0  # ... and it is read-only


@pytest.mark.parametrize(('field', 'value', 'match'), [
    ('x_m', [0.0, np.nan, 1.0, 2.0], 'x_m must be finite'),
    ('t_s', [0.0, 1.0, 1.0, 2.0], 't_s must be strictly increasing'),
    ('y_m', [0.0, 1.0], 'y_m has 2 rows'),
    ('nearest_mine_range_m', [1.0, -1.0, np.inf, 2.0], 'nearest_mine_range_m must be >= 0'),
    ('mode', [0, 1, 7, 0], 'mode must be in 0..4'),  # 4: BLOCKED (planned mode)
    ('leg_index', [0, 0.5, 1, 1], 'leg_index must hold integers'),
    ('sigma', np.zeros((N, 2)), r'sigma must have shape \(N, 3\)'),
    ('truth_mines_xy_m', [[1.0, np.inf]], 'truth_mines_xy_m must be finite'),
])
def test_invalid_fields_are_named(field, value, match):
    with pytest.raises(RecordError, match=match):
        MissionRecord.from_arrays(arrays(**{field: value}))


def test_from_arrays_rejects_unknown_and_missing_fields():
    with pytest.raises(RecordError, match=r"unknown fields \['speed'\]"):
        MissionRecord.from_arrays(arrays(speed=np.zeros(N)))
    partial = arrays()
    del partial['rpm']
    with pytest.raises(RecordError, match=r"missing fields \['rpm'\]"):
        MissionRecord.from_arrays(partial)


def test_meta_round_trips_through_a_dict_and_validates():
    meta = MissionMeta(scenario_name='IV-2', avoid_range_m=3.0, waypoints_xy_m=[[0, 0], [9, 1]],
                       extra={'seed': 4})
    back = MissionMeta.from_dict(meta.to_dict())
    assert back.to_dict() == meta.to_dict()
    assert MissionMeta.from_dict({'avoid_range_m': 2.0, 'other': 1}).extra == {'other': 1}
    with pytest.raises(RecordError, match='avoid_range_m must be finite and > 0'):
        MissionMeta(avoid_range_m=-1.0)
    with pytest.raises(RecordError, match='waypoints_xy_m'):
        MissionMeta(waypoints_xy_m=[1.0, 2.0])
    assert ReferenceMode.FINISHED == 2


def test_with_meta_keeps_the_rows():
    rec = MissionRecord.from_arrays(arrays(), meta={'avoid_range_m': 1.0})
    other = rec.with_meta({'avoid_range_m': 2.0, 'scenario_name': 'b'})
    np.testing.assert_array_equal(other.x_m, rec.x_m)
    assert other.mission_meta.avoid_range_m == 2.0 and rec.mission_meta.avoid_range_m == 1.0
