"""`gyrofree export` and `gf.export` read back by the tools brain-model users have: the LS-DYNA
deck by PyDYNA's `Deck` reader, the MAT-file by `scipy.io.loadmat`, the Abaqus input by its
data lines. The kinematics are closed form (a turn about a fixed axis after 20 ms at rest, a
translation pulse in space), written here with numpy: the truth is not gyrofree's."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import gyrofree as gf
from test_gyrofree import cli

G = 9.80665
N_AXIS = np.array([1.0, 2.0, -2.0]) / 3.0


def _space(start, rate=10_000.0, duration=0.08, pulse=0.015):
    t = np.arange(int(round(duration * rate)) + 1) / rate
    tau = np.clip((t - start) / pulse, 0.0, 1.0)
    on = (t >= start) & (t <= start + pulse)
    return np.where(on, np.sin(np.pi * tau) ** 2, 0.0)[:, None] * np.array([300.0, -150.0, 200.0])


def closed_form(start=0.02, rate=10_000.0, duration=0.08, amp=1.2, pulse=0.015):
    t = np.arange(int(round(duration * rate)) + 1) / rate
    tau = np.clip((t - start) / pulse, 0.0, 1.0)
    on = (t >= start) & (t <= start + pulse)
    theta = amp * (1 - np.cos(np.pi * tau)) / 2
    rate_ = np.where(on, amp * np.pi / (2 * pulse) * np.sin(np.pi * tau), 0.0)
    acc_ = np.where(on, amp * np.pi**2 / (2 * pulse**2) * np.cos(np.pi * tau), 0.0)
    omega = rate_[:, None] * N_AXIS
    alpha = acc_[:, None] * N_AXIS
    q = np.column_stack([np.cos(theta / 2), np.sin(theta / 2)[:, None] * N_AXIS])
    a_space = np.where(on, np.sin(np.pi * tau) ** 2, 0.0)[:, None] * np.array([300.0, -150.0, 200.0])
    # Rotation matrices body -> space (Rodrigues about the fixed axis).
    K = np.array([[0, -N_AXIS[2], N_AXIS[1]], [N_AXIS[2], 0, -N_AXIS[0]], [-N_AXIS[1], N_AXIS[0], 0]])
    R = np.eye(3) + np.sin(theta)[:, None, None] * K + (1 - np.cos(theta))[:, None, None] * (K @ K)
    g = np.array([0.0, 0.0, -G])
    f_body = np.einsum("nji,nj->ni", R, a_space - g)
    a_body = np.einsum("nji,nj->ni", R, a_space)
    return t, omega, alpha, q, f_body, a_body


def write_kinematics(path, start=0.02):
    t, omega, alpha, q, f, a = closed_form(start)
    cols = np.column_stack([t, omega, alpha, q, f, np.linalg.norm(f, axis=1)])
    header = "t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,acc_x,acc_y,acc_z,acc_mag"
    np.savetxt(path, cols, delimiter=",", header=header, comments="", fmt="%.17g")
    return t, omega, alpha, a


def kinematics(start=0.02):
    t, omega, alpha, q, f, _ = closed_form(start)
    return gf.Kinematics({"t": t, "omega": omega, "alpha": alpha, "acc": f, "orientation": q})


def rel(got, want):
    return np.max(np.abs(np.asarray(got) - want)) / np.max(np.abs(want))


def test_lsdyna_deck_reads_back_in_pydyna(tmp_path):
    from ansys.dyna.core import Deck

    kin = tmp_path / "k.csv"
    t, omega, alpha, a = write_kinematics(kin)
    out = tmp_path / "head.k"
    subprocess.run([cli(), "export", str(kin), "--to", "lsdyna", "--out", str(out), "--units", "mm-ms-kg",
                    "--axes=-y,x,z", "--part", "3"], check=True, capture_output=True)
    deck = Deck()
    deck.loads(out.read_text())
    curves = {k.lcid: k.curves for k in deck.keywords if type(k).__name__ == "DefineCurve"}
    motions = [k for k in deck.keywords if type(k).__name__ == "BoundaryPrescribedMotionRigidLocal"]
    assert sorted(curves) == list(range(1001, 1007))
    assert [(m.pid, m.dof, m.vad, m.lcid) for m in motions] == [
        (3, 5, 0, 1001), (3, 6, 0, 1002), (3, 7, 0, 1003), (3, 1, 1, 1004), (3, 2, 1, 1005), (3, 3, 1, 1006)]
    mapped = lambda v: np.column_stack([-v[:, 1], v[:, 0], v[:, 2]])
    for axis in range(3):
        c = curves[1001 + axis]
        assert rel(c["a1"].to_numpy(), t * 1e3) < 1e-12
        assert rel(c["o1"].to_numpy(), mapped(omega)[:, axis] / 1e3) < 1e-6
        c = curves[1004 + axis]
        assert rel(c["o1"].to_numpy(), mapped(a)[:, axis] * 1e-3) < 1e-6
    # gf.export with the same options writes the same file.
    out2 = tmp_path / "head2.k"
    gf.export(kinematics(), out2, to="lsdyna", units="mm-ms-kg", axes="-y,x,z", part=3)
    strip = lambda text: [l for l in text.splitlines() if not l.startswith("$ source:")]
    assert strip(out2.read_text()) == strip(out.read_text())


def test_mat_file_reads_back_in_scipy(tmp_path):
    import scipy.io

    k1, k2 = tmp_path / "a.csv", tmp_path / "b.csv"
    r1 = write_kinematics(k1)
    r2 = write_kinematics(k2, start=0.03)
    out = tmp_path / "impacts.mat"
    subprocess.run([cli(), "export", str(k1), str(k2), "--to", "mat", "--out", str(out)],
                   check=True, capture_output=True)
    m = scipy.io.loadmat(out)
    impact = m["impact"]
    assert impact.shape == (1, 2)
    assert set(impact.dtype.names) == {"t", "ang_vel", "ang_acc", "lin_acc_CG"}
    for i, (t, omega, alpha, a) in enumerate((r1, r2)):
        e = impact[0, i]
        assert e["t"].shape == (len(t), 1) and e["ang_vel"].shape == (len(t), 3)
        assert e["ang_acc"].shape == (len(t), 3) and e["lin_acc_CG"].shape == (len(t), 3)
        assert rel(e["t"][:, 0], t) < 1e-15
        assert rel(e["ang_vel"], omega) < 1e-12
        assert rel(e["ang_acc"], alpha) < 1e-12
        assert rel(e["lin_acc_CG"], a / G) < 1e-9
    info = str(m["gyrofree_info"][0])
    assert "a.csv" in info and "b.csv" in info and "gravity: removed" in info
    # One Kinematics from Python: a 1 x 1 struct; without translation no lin_acc_CG.
    out2 = tmp_path / "one.mat"
    gf.export([kinematics()], out2, to="mat", translation=False)
    impact = scipy.io.loadmat(out2)["impact"]
    assert impact.shape == (1, 1) and set(impact.dtype.names) == {"t", "ang_vel", "ang_acc"}


def abaqus_amplitudes(text):
    """The (time, value) data of each `*AMPLITUDE` of an Abaqus input, by name."""
    amps, name = {}, None
    for line in text.splitlines():
        if line.startswith("**"):
            continue
        if line.startswith("*AMPLITUDE"):
            name = line.split("NAME=")[1].split(",")[0]
            amps[name] = []
        elif line.startswith("*"):
            name = None
        elif name:
            amps[name] += [float(x) for x in line.split(",")]
    return amps


def test_abaqus_amplitudes_equal_omega(tmp_path):
    kin = tmp_path / "k.csv"
    t, omega, alpha, a = write_kinematics(kin)
    out = tmp_path / "head.inp"
    gf.export(str(kin), out, to="abaqus", node="HEAD_RP")
    amps = abaqus_amplitudes(out.read_text())
    for axis, n in enumerate("XYZ"):
        v = np.array(amps[f"GYROFREE_OMEGA_{n}"]).reshape(-1, 2)
        assert rel(v[:, 0], t) < 1e-15 and rel(v[:, 1], omega[:, axis]) < 1e-12
    assert "HEAD_RP, 4, 4, 1.0" in out.read_text()
    # Along fixed axes the translations are the space acceleration (the head turns 69 degrees).
    gf.export(str(kin), out, to="abaqus", fixed_axes=True)
    amps = abaqus_amplitudes(out.read_text())
    a_space = _space(0.02)
    for axis, n in enumerate("XYZ"):
        v = np.array(amps[f"GYROFREE_ACC_{n}"]).reshape(-1, 2)
        assert rel(v[:, 1], a_space[:, axis]) < 1e-9
        assert rel(v[:, 1], a[:, axis]) > 0.05


def test_bad_exports_raise_and_write_nothing(tmp_path):
    kin = tmp_path / "k.csv"
    write_kinematics(kin)
    out = tmp_path / "o.k"
    for kwargs, want in [
        ({"to": "nastran"}, "nastran"),
        ({"units": "cm-s-g"}, "cm-s-g"),
        ({"axes": "x,x,z"}, "signed permutation"),
        ({"axes": "-x,y,z"}, "mirror"),
        ({"part": 0}, "part"),
    ]:
        with pytest.raises(gf.InputError, match=want):
            gf.export(str(kin), out, **kwargs)
        assert not out.exists()
    with pytest.raises(gf.InputError, match="refusing to overwrite"):
        gf.export(str(kin), kin)
    with pytest.raises(gf.InputError, match="translation=False"):
        gf.export(kinematics(start=0.0), out)
    assert not out.exists()
    gf.export(kinematics(start=0.0), out, translation=False)
    lines = out.read_text().splitlines()
    assert sum(l == "*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL" for l in lines) == 3
