"""The well-kept libraries the package leans on instead of hand-written copies: rotations
through scipy.spatial.transform.Rotation, progress through tqdm, one atomic write."""

import os
import stat

import numpy as np

from dustagg import atomic
from dustagg.aggregates import io as agg_io
from dustagg.aggregates.core import Progress, random_rotation


def test_random_rotation_is_the_quaternion_rotation():
    """Rotation of the unit quaternion (w, x, y, z) of four normal deviates, against the
    textbook matrix written out by hand."""
    for seed in range(5):
        R = random_rotation(np.random.default_rng(seed))
        w, x, y, z = (q := np.random.default_rng(seed).normal(size=4)) / np.linalg.norm(q)
        hand = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(R, hand, rtol=0, atol=1e-14)
        np.testing.assert_allclose(R @ R.T, np.eye(3), rtol=0, atol=1e-14)
        assert np.linalg.det(R) > 0


def test_random_rotations_are_uniform():
    """Uniform on SO(3): the rotated x axis is isotropic (mean 0, <x_i^2> = 1/3) and the
    rotation angle has density (1 - cos t)/pi, mean pi/2 + 2/pi."""
    rng = np.random.default_rng(1)
    Rs = np.array([random_rotation(rng) for _ in range(20000)])
    ex = Rs[:, :, 0]
    assert np.all(np.abs(ex.mean(axis=0)) < 0.02)
    np.testing.assert_allclose((ex ** 2).mean(axis=0), 1 / 3, rtol=0, atol=0.01)
    angle = np.arccos(np.clip((np.trace(Rs, axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert abs(angle.mean() - (np.pi / 2 + 2 / np.pi)) < 0.02


def test_progress_is_tqdm_on_stderr(capsys):
    p = Progress("BPCA", 100, enabled=True, interval=0.0)
    for k in range(0, 101, 25):
        p.update(k)
    p.close()
    err = capsys.readouterr().err
    assert "BPCA" in err and "100/100" in err
    q = Progress("BPCA", 100, enabled=False)
    q.update(50)
    q.close()
    assert capsys.readouterr().err == ""


def test_one_atomic_write_with_the_usual_file_mode(tmp_path):
    """dustagg.atomic is the one implementation (the aggregates' writers use it): complete
    files, no temporary left behind, the mode of a normally created file."""
    assert not hasattr(agg_io, "atomic_write")
    umask = os.umask(0)
    os.umask(umask)
    target = tmp_path / "a.json"
    atomic.atomic_write_json(target, {"x": 1})
    assert target.read_text() == '{\n  "x": 1\n}\n'
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_durable_writes_fsync_and_checkpoints_do_not(tmp_path, monkeypatch):
    """atomic_write_* fsync the file and its folder by default; durable=False (a runner's
    per-chunk checkpoint: Progress.checkpoint) writes the same complete file without them."""
    from dustagg.campaign.campaign import Progress

    calls = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append(fd), real(fd)))
    atomic.atomic_write_json(tmp_path / "d.json", {"x": 1})
    assert len(calls) == 2  # the file, then its folder
    calls.clear()
    atomic.atomic_write_json(tmp_path / "n.json", {"x": 1}, durable=False)
    assert calls == [] and (tmp_path / "n.json").read_text() == '{\n  "x": 1\n}\n'
    (tmp_path / "r.restart").write_bytes(b"r")
    prog = Progress(tmp_path / "progress.json")
    prog.checkpoint("r.restart", step=5)
    assert calls == [] and Progress.load(tmp_path / "progress.json").step == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json", "n.json", "progress.json",
                                                          "r.restart"]
