"""The monitor picture (drivers.ur.plot), checked by its pixels."""

import numpy as np
import pytest

pytest.importorskip("pyvista", reason="the viz extra is installed by .ci/run; this guards bare installs")


def test_monitor_plot(tmp_path):
    from drivers.ur.monitor import COLUMNS, read_monitor
    from drivers.ur.plot import plot_monitor

    rows = [
        [i * 0.1, "ok" if i != 5 else "gap (disconnected)", i * 0.1] + [0.0] * 18 + [1e-3 * i, 2e-3] for i in range(10)
    ]
    p = tmp_path / "m.csv"
    p.write_text(",".join(COLUMNS) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    assert len(read_monitor(p)["time"]) == 10
    img = plot_monitor(p, tmp_path / "m.png", window_size=(400, 300))
    assert img.shape == (300, 400, 3) and (tmp_path / "m.png").stat().st_size > 1000
    # The error line is drawn blue, the gap marker red.
    assert np.any((img[..., 2] > 150) & (img[..., 0] < 80)) and np.any((img[..., 0] > 150) & (img[..., 2] < 80))
