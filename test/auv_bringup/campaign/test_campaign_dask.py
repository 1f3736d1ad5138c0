"""auv-campaign on a real Dask cluster (distributed.LocalCluster on loopback)."""
from __future__ import annotations

from pathlib import Path

import yaml
from distributed import LocalCluster
from test.auv_bringup.campaign.test_campaign import SMALL

from auv_bringup.campaign.cli import main, read_jsonl


def test_campaign_on_local_cluster(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / 'c.yaml'
    path.write_text(yaml.safe_dump(SMALL))
    out_dask, out_local = tmp_path / 'dask', tmp_path / 'local'
    with LocalCluster(n_workers=2, threads_per_worker=1, host='127.0.0.1',
                      dashboard_address=None) as cluster:
        assert main([str(path), '--out', str(out_dask), '--scheduler',
                     cluster.scheduler_address, '--no-figures']) == 0
    assert 'Dask cluster' in capsys.readouterr().err
    assert main([str(path), '--out', str(out_local), '--workers', '1', '--no-figures']) == 0
    timing = {'wall_time_s', 'real_time_factor'}

    def metrics(out: Path) -> dict[str, dict[str, object]]:
        return {r['case_id']: {k: v for k, v in r['metrics'].items() if k not in timing}
                for r in read_jsonl(out / 'runs.jsonl')}
    on_cluster = metrics(out_dask)
    assert len(on_cluster) == 4
    assert on_cluster == metrics(out_local)  # same runs, same numbers, wherever they ran
    assert (out_dask / 'runs.csv').exists()
    assert (out_dask / 'summary.json').exists()
