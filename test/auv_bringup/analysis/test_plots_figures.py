"""Figures: non-blank PNGs, thesis axes (Y east horizontal), units, and no ROS import."""
from __future__ import annotations

import os
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest

from auv_bringup.errors import BringupError
from auv_bringup.analysis.plots import FIGURES, write_figures
from auv_bringup.analysis.mission_record import MissionRecord
from auv_common.units import M_TO_FT
from test.support.paths import REPO


def avoidance_record() -> MissionRecord:
    """A path bending 6 m east around a mine at (50, 1) and a vehicle lagging it."""
    n = 800
    t = np.arange(n) * 0.1
    xd = 0.7 * t * 1.8
    yd = 6.0 * np.exp(-((xd - 50.0) / 12.0) ** 2)
    heading = np.arctan(np.gradient(yd, xd))
    kappa = np.gradient(heading, xd)
    arrays = dict(
        t_s=t, x_m=xd - 0.3, y_m=yd + 0.2 * np.sin(t / 5), psi_rad=heading, u_m_s=np.full(n, 0.7),
        v_m_s=np.zeros(n), r_rad_s=np.zeros(n), ref_heading_rad=heading, ref_x_m=xd, ref_y_m=yd,
        ref_speed_m_s=np.full(n, 0.7), curvature_per_m=kappa, dkds_per_m2=np.gradient(kappa, xd),
        dkds_path_per_m2=np.zeros(n), dkds_avoid_per_m2=np.gradient(kappa, xd),
        arc_length_m=xd, nearest_mine_range_m=np.hypot(xd - 50.0, yd - 1.0),
        leg_index=np.zeros(n, int), waypoints_reached=np.zeros(n, int), mode=np.zeros(n, int),
        rpm=np.full(n, 480.0), bow_rudder_rad=np.clip(kappa * 8, -0.43, 0.43),
        stern_rudder_rad=np.clip(-kappa * 5, -0.43, 0.43),
        sigma=np.column_stack([np.sin(t), np.cos(t), np.sin(t / 2)]) * 0.1,
        mine_estimates_xy_m=[[50.2, 1.1]], mine_estimate_counts=[7], truth_mines_xy_m=[[50, 1]])
    meta = dict(scenario_name='figure test', avoid_range_m=5.0, rudder_limit_rad=0.4363,
                waypoints_xy_m=[[0.0, 0.0], [100.0, 0.0]])
    return MissionRecord.from_arrays(arrays, meta=meta)


def test_every_figure_is_a_non_blank_png(tmp_path):
    paths = write_figures(avoidance_record(), tmp_path, units='ft')
    assert [p.stem for p in paths] == list(FIGURES)
    for path in paths:
        img = mpimg.imread(path)
        assert img.ndim == 3 and min(img.shape[:2]) >= 300
        # a blank (all-white) canvas has zero spread; drawn lines and text give plenty
        ink = (img[..., :3] < 0.9).any(axis=2).mean()
        assert ink > 0.01, f'{path.name} is almost blank ({ink:.4f} inked)'


@pytest.mark.parametrize(('units', 'scale'), [('m', 1.0), ('ft', M_TO_FT)])
def test_position_plot_has_east_horizontal_and_north_vertical(units, scale):
    record = avoidance_record()
    fig = FIGURES['position'](record, scale, units)
    ax = fig.axes[0]
    desired = next(ln for ln in ax.lines if ln.get_label() == 'desired path')
    vehicle = next(ln for ln in ax.lines if ln.get_label() == 'vehicle')
    assert desired.get_linestyle() == '--' and vehicle.get_linestyle() == '-'
    np.testing.assert_array_equal(desired.get_xdata(), record.ref_y_m * scale)
    np.testing.assert_array_equal(desired.get_ydata(), record.ref_x_m * scale)
    mine = next(ln for ln in ax.lines if ln.get_label() == 'mine (true)')
    assert mine.get_marker() == '*'
    np.testing.assert_array_equal(mine.get_xydata(), [[1.0 * scale, 50.0 * scale]])
    circles = [ln for ln in ax.lines if ln.get_linestyle() == ':' and ln.get_color() == 'r']
    radius = np.hypot(circles[0].get_xdata() - scale, circles[0].get_ydata() - 50 * scale)
    np.testing.assert_allclose(radius, 5.0 * scale, rtol=1e-12)  # the R_avoid circle
    assert ax.get_xlabel() == f'Y east ({units})' and ax.get_ylabel() == f'X north ({units})'


def test_orders_plot_is_in_degrees():
    record = avoidance_record()
    ax = FIGURES['orders'](record, 1.0, 'm').axes[0]
    bow = next(ln for ln in ax.lines if ln.get_label().startswith('bow'))
    np.testing.assert_allclose(bow.get_ydata(), np.degrees(record.bow_rudder_rad), rtol=1e-12)


def test_bad_units_and_names_are_rejected(tmp_path):
    with pytest.raises(BringupError, match='units'):
        write_figures(avoidance_record(), tmp_path, units='yd')  # type: ignore[arg-type]
    with pytest.raises(BringupError, match='unknown figures'):
        write_figures(avoidance_record(), tmp_path, names=('nope',))


def test_analysis_modules_import_no_ros():
    code = ('import sys, auv_bringup.analysis.plots, auv_bringup.analysis.metrics, '
            'auv_bringup.bags.bag_io, auv_bringup.analysis.cli, '
            'auv_bringup.analysis.mission_record, auv_bringup.bags.viz, '
            'auv_bringup.bags.clock, auv_bringup.bags.repair; '
            'bad = [m for m in sys.modules if m.startswith(("rclpy", "rosidl", "rmw"))]; '
            'assert not bad, bad')
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(
        str(REPO / p) for p in ('auv_common', 'auv_dynamics', 'bringup_scripts'))}
    proc = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                          text=True, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr


def _with(record: MissionRecord, **arrays) -> MissionRecord:
    fields = {f: getattr(record, f) for f in (
        't_s', 'x_m', 'y_m', 'psi_rad', 'u_m_s', 'v_m_s', 'r_rad_s', 'ref_heading_rad',
        'ref_x_m', 'ref_y_m', 'ref_speed_m_s', 'curvature_per_m', 'dkds_per_m2',
        'dkds_path_per_m2', 'dkds_avoid_per_m2', 'arc_length_m', 'nearest_mine_range_m',
        'leg_index', 'waypoints_reached', 'mode', 'rpm', 'bow_rudder_rad', 'stern_rudder_rad')}
    return MissionRecord.from_arrays({**fields, **arrays}, meta=record.meta)


def test_a_tiny_speed_ripple_is_not_blown_up_by_offset_notation():
    """III-2: the speed order constant to +-2e-5 ft/s: no offset text, a sensible y span."""
    base = avoidance_record()
    n = base.n_steps
    rpm = 480.0 + 2e-5 / (base.mission_meta.speed_per_rpm_m_s * M_TO_FT) * np.sin(
        np.arange(n))
    fig = FIGURES['orders'](_with(base, rpm=rpm), M_TO_FT, 'ft')
    fig.canvas.draw()
    right = fig.axes[1]
    assert right.yaxis.get_major_formatter().get_offset() == ''
    lo, hi = right.get_ylim()
    speed = 480.0 * base.mission_meta.speed_per_rpm_m_s * M_TO_FT
    assert hi - lo >= 0.09 * speed  # at least MIN_SPAN (5 %) either side of the value


def test_orders_stop_at_the_first_finished_step():
    """IV-5: the zero command after FINISHED is not drawn (no vertical spike at the end)."""
    base = avoidance_record()
    n = base.n_steps
    mode = np.zeros(n, int)
    mode[600:] = 2  # FINISHED: the path stops, the command drops to zero
    arc = np.minimum(base.arc_length_m, base.arc_length_m[600])
    rpm = np.where(np.arange(n) > 600, 0.0, 480.0)
    fig = FIGURES['orders'](_with(base, mode=mode, arc_length_m=arc, rpm=rpm), 1.0, 'm')
    for ax in fig.axes:
        for line in ax.get_lines():
            if len(line.get_xdata()) > 2:
                assert len(line.get_xdata()) == 601
    speed = fig.axes[1].get_lines()[0].get_ydata()
    assert speed.min() > 0.0  # the dropped zero order is not drawn


@pytest.mark.parametrize(('fmt', 'magic'), [('svg', b'<?xml'), ('pdf', b'%PDF'),
                                        ('png', b'\x89PNG')])
def test_figure_formats(tmp_path, fmt, magic):
    paths = write_figures(avoidance_record(), tmp_path, names=('position',), fmt=fmt)
    assert paths == [tmp_path / f'position.{fmt}']
    assert paths[0].read_bytes()[:len(magic)] == magic
    with pytest.raises(BringupError, match='format must be one of'):
        write_figures(avoidance_record(), tmp_path, fmt='jpg')
