"""Each constant of the vehicle contract is written once, in auv_common.

Topic names, frame ids, the actuator limits of Appendix A (500 rpm, 25 deg, 2.3 ft/s) and the
QoS history depths appear as literals only under auv_common/; every other module (packages,
bringup scripts, benchmarks) imports them. Read from the code, not the text: docstrings and
comments are prose and may quote the values (docs and tests are not scanned).
"""
from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

from auv_common.frames import FRAME_BODY, FRAME_MAP
from auv_common.limits import RPM_MAX, RUDDER_LIMIT_DEG, UMAX_FT_S
from auv_common.modes import MODE_CODES, GuidanceMode, ReferenceMode
from auv_common.qos import LATCHED_DEPTH, STREAM_DEPTH
from auv_common.topics import TOPICS

from test.support.paths import REPO as ROOT
#: Code: the packages, the bringup scripts and the benchmarks (not test/ and docs/).
PRODUCT = ['auv_dynamics', 'auv_autopilot', 'auv_guidance', 'auv_sonar_sim', 'auv_bridge',
           'bringup_scripts', 'bench']
SKIP_PARTS = {'build', 'install', 'log', '__pycache__'}
#: Copies still to be removed elsewhere: path -> why (keep this list short).
ALLOWED: dict[str, str] = {}
TOPIC_NAMES = {n.lstrip('/') for n in TOPICS.values()}  # relative; '/clock' -> 'clock'
FRAMES = {FRAME_MAP, FRAME_BODY}


def _sources() -> Iterator[Path]:
    for top in PRODUCT:
        for path in sorted((ROOT / top).rglob('*.py')):
            if not SKIP_PARTS & set(path.relative_to(ROOT).parts):
                yield path


def _docstrings(tree: ast.AST) -> set[int]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
    return out


def _number(node: ast.AST, value: float) -> bool:
    return (isinstance(node, ast.Constant) and not isinstance(node.value, bool)
            and isinstance(node.value, (int, float)) and node.value == value)


def _feet(node: ast.AST) -> bool:
    """``FT_TO_M`` (any module) or 0.3048."""
    return (_number(node, 0.3048) or (isinstance(node, ast.Name) and node.id == 'FT_TO_M')
            or (isinstance(node, ast.Attribute) and node.attr == 'FT_TO_M'))


def _func_name(call: ast.Call) -> str:
    f = call.func
    return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ''


def copies(source: str) -> list[tuple[int, str]]:
    """(line, what) of every contract constant written as a literal in ``source``."""
    tree = ast.parse(source)
    docs = _docstrings(tree)
    out = []
    for node in ast.walk(tree):
        line = getattr(node, 'lineno', 0)
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            text = node.value  # a name (an f-string part ends with one); prose has spaces
            if ' ' not in text:
                out += [(line, f'topic {t!r}') for t in sorted(TOPIC_NAMES)
                        if text.endswith('/' + t) or (text == t and '/' in t)]
                out += [(line, f'frame {f!r}') for f in sorted(FRAMES) if text == f]
        elif _number(node, RPM_MAX):
            out.append((line, f'rpm limit {RPM_MAX:g}'))
        elif isinstance(node, ast.Call):
            name = _func_name(node)
            if name in ('radians', 'deg') and any(_number(a, RUDDER_LIMIT_DEG) for a in node.args):
                out.append((line, f'rudder limit {name}({RUDDER_LIMIT_DEG:g})'))
            if name == 'ft' and any(_number(a, UMAX_FT_S) for a in node.args):
                out.append((line, f'Umax ft({UMAX_FT_S:g})'))
            out += [(line, f'QoS depth={kw.value.value!r}') for kw in node.keywords
                    if kw.arg == 'depth' and isinstance(kw.value, ast.Constant)]
            out += [(line, 'QoS depth (conditional literal)') for kw in node.keywords
                    if kw.arg == 'depth' and isinstance(kw.value, ast.IfExp)
                    and any(_number(v, d) for v in (kw.value.body, kw.value.orelse)
                            for d in (STREAM_DEPTH, LATCHED_DEPTH))]
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult) and (
                (_number(node.left, UMAX_FT_S) and _feet(node.right))
                or (_number(node.right, UMAX_FT_S) and _feet(node.left))):
            out.append((line, f'Umax {UMAX_FT_S:g} ft in metres'))
    return sorted(set(out))


def test_the_scanner_finds_each_kind_of_copy() -> None:
    code = ('"""Doc: auv/odometry, map_ned, 500 rpm."""\n'
            "a = 'auv/guidance/route'\nb = f'{ns}/auv/odometry'\nc = 'map_ned'\n"
            'd = 500.0\ne = math.radians(25.0)\nf = ft(2.3)\ng = 2.3 * FT_TO_M / d\n'
            'h = QoSProfile(depth=100)\ni = QoSProfile(depth=1 if x else 100)\n'
            "j = 'base_link_frd'  # 500 rpm\nk = 50.0\nm = f(2.3 * n, help='in map_ned')\n"
            "o = ['auv/odometry is a topic']\np = '/clock'\n")
    found = copies(code)
    assert [line for line, _ in found] == [2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 15], found
    assert copies("d = {'clock': 1, 'diagnostics': 2}") == []


def test_contract_constants_are_written_only_in_auv_common() -> None:
    found = {}
    for path in _sources():
        rel = path.relative_to(ROOT).as_posix()
        hits = copies(path.read_text())
        if hits and rel not in ALLOWED:
            found[rel] = hits
    assert found == {}, found


def test_the_allow_list_holds_only_files_that_still_copy() -> None:
    for rel in ALLOWED:
        assert copies((ROOT / rel).read_text()), f'{rel}: no copy left, drop it from ALLOWED'


def test_guidance_modes_have_one_mapping_to_the_message_codes() -> None:
    from auv_msgs.msg import GuidanceReference

    assert set(MODE_CODES) == set(GuidanceMode)
    assert sorted(MODE_CODES.values()) == list(ReferenceMode)
    for mode, code in MODE_CODES.items():
        assert getattr(GuidanceReference, f'MODE_{code.name}') == int(code), mode
        assert code.name == mode.name


def test_the_rclpy_profiles_are_the_plain_settings() -> None:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    from auv_common.ros.qos import QOS_CLOCK, QOS_LATCHED, QOS_SENSOR, QOS_STREAM

    for profile, depth, reliability, durability in (
            (QOS_STREAM, 100, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),
            (QOS_CLOCK, 100, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),
            (QOS_LATCHED, 1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL),
            (QOS_SENSOR, 100, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)):
        assert (profile.history, profile.depth, profile.reliability, profile.durability) == (
            HistoryPolicy.KEEP_LAST, depth, reliability, durability)


def test_the_contract_core_imports_no_rclpy() -> None:
    import subprocess
    import sys

    code = ('import sys, auv_common, auv_common.topics, auv_common.frames, auv_common.qos, '
            'auv_common.message_rules, auv_common.modes, auv_common.limits, auv_common.units, '
            'auv_common.param_schema, auv_common.flat_params, auv_common.safe_yaml, '
            'auv_common.jit, auv_common.errors\n'
            'bad = [m for m in sys.modules if m.startswith(("rclpy", "rosidl", "rmw"))]\n'
            'assert not bad, bad\n')
    run = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60, check=False)
    assert run.returncode == 0, run.stderr
