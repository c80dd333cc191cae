"""The Python package as a user calls it: closed-form motions, equality with the command line
(bit for bit), bad input (one-line InputError, never a crash), every array layout numpy gives,
and threads running records in parallel with the GIL released."""

import json
import os
import pathlib
import subprocess
import threading

import numpy as np
import pytest

import gyrofree as gf

ROOT = pathlib.Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"
MOUTHGUARD = FIXTURES / "arrays" / "mouthguard-tetra.json"


def cli():
    """The gyrofree binary: $GYROFREE_BIN, else the workspace's build."""
    env = os.environ.get("GYROFREE_BIN")
    if env:
        return env
    built = [p for p in (ROOT / "target" / "release" / "gyrofree", ROOT / "target" / "debug" / "gyrofree") if p.exists()]
    if built:
        # The newest build: a stale one would compare against old code.
        return str(max(built, key=lambda p: p.stat().st_mtime))
    # In CI (.ci/run sets GYROFREE_BIN; CI is set) a missing binary is a failure, not a skip.
    if os.environ.get("CI"):
        pytest.fail("no gyrofree binary in CI: .ci/run must build it and set GYROFREE_BIN")
    pytest.skip("no gyrofree binary (set GYROFREE_BIN or cargo build -p gyrofree-cli)")


def tetra(scale=0.04):
    """Four triads at the corners of a tetrahedron, axes aligned with the body."""
    sensors = []
    for i, p in enumerate([[0, 0, 0], [scale, 0, 0], [0, scale, 0], [0, 0, scale]]):
        sensors.append(
            {"name": f"s{i}", "position": p, "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
        )
    return {"name": "tetra", "reference_point": [0.01, 0.02, 0.005], "sensors": sensors}


def hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def closed_form_readings(array_dict, t, omega, alpha, q_body):
    """Exact readings of triads with identity axes: m = P X + q at each sensor."""
    rows = []
    for k, tk in enumerate(t):
        p = hat(alpha[k]) + hat(omega[k]) @ hat(omega[k])
        row = []
        for s in array_dict["sensors"]:
            row.extend(p @ np.array(s["position"], float) + q_body[k])
        rows.append(row)
    return np.array(rows)


def test_closed_form_spin_up_about_a_fixed_axis():
    # ω = α t about a fixed axis (α constant): ω exact, orientation angle ½ α t².
    d = tetra()
    array = gf.Array.from_dict(d)
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    t = np.arange(2000) * 1e-4
    a0 = 300.0
    omega = np.outer(a0 * t, axis)
    alpha = np.tile(a0 * axis, (len(t), 1))
    q = np.tile([0.0, 0.0, 9.80665], (len(t), 1))
    m = closed_form_readings(d, t, omega, alpha, q)
    kin = gf.reconstruct(array, t, m, method="integrate")
    assert np.abs(kin.omega - omega).max() < 1e-9 * np.abs(omega).max()
    assert np.abs(kin.alpha - alpha).max() < 1e-9 * a0
    angle = 2 * np.arctan2(np.linalg.norm(kin.orientation[:, 1:], axis=1), np.abs(kin.orientation[:, 0]))
    theta = 0.5 * a0 * t**2  # up to 6 rad: the rotation angle in [0, π] is its wrap
    wrapped = np.abs((theta + np.pi) % (2 * np.pi) - np.pi)
    assert np.abs(angle - wrapped).max() < 1e-9
    # The specific force at the reference point: P X_ref + q.
    x = np.array(d["reference_point"])
    want = np.array([(hat(alpha[k]) + hat(omega[k]) @ hat(omega[k])) @ x + q[k] for k in range(len(t))])
    assert np.abs(kin.acc - want).max() < 1e-9
    # The fused method needs no ω(0): a body already spinning at 50 rad/s whose rate oscillates
    # (a constant α cannot tell the sign of ω from a constant α bias: issue "Every array").
    omega2 = np.outer(50.0 + 30.0 * np.sin(20.0 * t), axis)
    alpha2 = np.outer(600.0 * np.cos(20.0 * t), axis)
    m2 = closed_form_readings(d, t, omega2, alpha2, q)
    fused = gf.reconstruct(array, t, m2)
    assert np.abs(fused.omega - omega2).max() < 1e-6 * np.abs(omega2).max()


def demo_files(tmp_path):
    subprocess.run([cli(), "demo", "--out-dir", str(tmp_path)], check=True, capture_output=True)
    return tmp_path


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


@pytest.mark.parametrize("method", ["fused", "integrate", "sqrt"])
def test_equal_to_the_command_line_bit_for_bit(tmp_path, method):
    d = demo_files(tmp_path)
    array = gf.Array.from_json(d / "array.json")
    t, m = gf.read_data(array, d / "data.csv")
    for quality, flag in [(False, []), (True, ["--quality"])]:
        out = tmp_path / f"k_{method}_{quality}.csv"
        subprocess.run(
            [cli(), "reconstruct", "--array", str(d / "array.json"), "--data", str(d / "data.csv"),
             "--out", str(out), "--method", method, "--cfc", "1000", "--output-cfc", "600", *flag],
            check=True, capture_output=True,
        )
        header, rows = read_csv(out)
        kin = gf.reconstruct(array, t, m, method=method, cfc=1000, output_cfc=600, quality=quality)
        # The CSV holds the shortest representation that reads back to the same float64.
        assert np.array_equal(rows[:, 0], kin.t)
        assert np.array_equal(rows[:, 1:4], kin.omega)
        assert np.array_equal(rows[:, 4:7], kin.alpha)
        assert np.array_equal(rows[:, 7:11], kin.orientation)
        assert np.array_equal(rows[:, 11:14], kin.acc)
        if quality:
            assert header[-1] == "quality"
            assert np.array_equal(rows[:, 15], kin.quality)
    # metrics: the same keys and values as metrics --json on the written file.
    out = tmp_path / f"k_{method}_False.csv"
    cli_json = json.loads(
        subprocess.run([cli(), "metrics", str(out), "--json"], check=True, capture_output=True).stdout
    )
    kin = gf.reconstruct(array, t, m, method=method, cfc=1000, output_cfc=600, quality=False)
    assert gf.metrics(kin) == cli_json
    kin.to_csv(tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_bytes() == out.read_bytes()


def test_metrics_options_match_the_command_line(tmp_path):
    d = demo_files(tmp_path)
    array = gf.Array.from_json(d / "array.json")
    t, m = gf.read_data(array, d / "data.csv")
    kin = gf.reconstruct(array, t, m, quality=False)
    out = tmp_path / "k.csv"
    kin.to_csv(out)
    args = ["--bric", "average", "--hic-interpolate", "--hic-window", "8", "--damage-convention",
            "as-is", "--damage-window", "0.01,0.05"]
    cli_json = json.loads(
        subprocess.run([cli(), "metrics", str(out), "--json", *args], check=True, capture_output=True).stdout
    )
    py = gf.metrics(kin, bric="average", hic_interpolate=True, hic_windows=[8],
                    damage_convention="as-is", damage_window=(0.01, 0.05))
    assert py == cli_json


def test_every_numpy_layout_gives_the_same_numbers(tmp_path):
    d = demo_files(tmp_path)
    array = gf.Array.from_json(d / "array.json")
    t, m = gf.read_data(array, d / "data.csv")
    base = gf.reconstruct(array, t, m)
    fortran = np.asfortranarray(m)
    wide = np.zeros((m.shape[0] * 2, m.shape[1] * 3))
    wide[::2, ::3] = m
    strided = wide[::2, ::3]
    assert not strided.flags["C_CONTIGUOUS"]
    for variant in (fortran, strided, m.tolist()):
        k = gf.reconstruct(array, t, variant)
        assert np.array_equal(k.omega, base.omega)
    k32 = gf.reconstruct(array, t.astype(np.float32).astype(np.float64), m.astype(np.float32))
    assert np.abs(k32.omega - base.omega).max() < 1e-3 * np.abs(base.omega).max()


def test_bad_input_is_one_line_input_error(tmp_path):
    array = gf.Array.from_json(MOUTHGUARD)
    t = np.arange(100) * 1e-4
    m = np.zeros((100, 12))
    cases = [
        (lambda: gf.reconstruct(array, t, m[:, :5]), "12 channels"),
        (lambda: gf.reconstruct(array, t[:50], m), "t has 50 samples"),
        (lambda: gf.reconstruct(array, t[::-1], m), "does not increase"),
        (lambda: gf.reconstruct(array, t, np.where(np.eye(100, 12) > 0, np.nan, m)), "not finite"),
        (lambda: gf.reconstruct(array, t, m, method="magic"), "unknown method"),
        (lambda: gf.reconstruct(array, t, m, cfc=123), "channel frequency class"),
        (lambda: gf.reconstruct(array, t[:3], m[:3]), "at least 8"),
        (lambda: gf.Array.from_json(tmp_path / "missing.json"), "missing.json"),
        (lambda: gf.Array.from_dict({"sensors": []}), "no sensors"),
        (lambda: gf.Array.from_dict({"sensors": [], "colour": 1}), "colour"),
        (lambda: gf.read_data(array, tmp_path / "missing.csv"), "missing.csv"),
        (lambda: gf.cfc_filter(np.ones(10), 0.0, 60), "fs"),
        (lambda: gf.simulate({"body": {}}, array), "scenario dict"),
    ]
    coplanar = {"sensors": [
        {"name": f"s{i}", "position": p, "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
        for i, p in enumerate([[0, 0, 0], [0.03, 0, 0], [0, 0.03, 0], [0.03, 0.03, 0]])
    ]}
    flat = gf.Array.from_dict(coplanar)
    cases.append((lambda: gf.reconstruct(flat, t, m), "cannot determine P and q"))
    for call, want in cases:
        with pytest.raises(gf.InputError) as e:
            call()
        msg = str(e.value)
        assert want in msg, msg
        assert "\n" not in msg, msg
        assert isinstance(e.value, ValueError)


def test_threads_run_records_in_parallel_with_the_gil_released():
    d = tetra()
    array = gf.Array.from_dict(d)
    n = 400_000
    t = np.arange(n) * 1e-4
    rng = np.random.default_rng(3)
    m = rng.normal(0.0, 0.5, (n, 12)) + np.tile([0, 0, 9.8], 4)
    ticks = [0]
    done = threading.Event()

    def work(out, i):
        out[i] = gf.reconstruct(array, t, m, method="integrate")

    results = [None, None]
    threads = [threading.Thread(target=work, args=(results, i)) for i in range(2)]
    for th in threads:
        th.start()

    def watch():
        while not done.is_set():
            ticks[0] += 1

    w = threading.Thread(target=watch)
    w.start()
    for th in threads:
        th.join()
    done.set()
    w.join()
    seq = gf.reconstruct(array, t, m, method="integrate")
    for r in results:
        assert np.array_equal(r.omega, seq.omega)
    # The watcher ran Python code while both reconstructions were in Rust.
    assert ticks[0] > 1000, ticks[0]


def test_field_filter_simulate_and_pandas():
    array = gf.Array.from_json(MOUTHGUARD)
    sc = json.loads((FIXTURES / "scenarios" / "helmet-impact.json").read_text())
    t, m, truth = gf.simulate(sc, array)
    assert m.shape == (len(t), len(array)) and truth.omega.shape == (len(t), 3)
    t2, m2, _ = gf.simulate(FIXTURES / "scenarios" / "helmet-impact.json", array)
    assert np.array_equal(m, m2)
    # Field: at the reference point the peak is the peak of |acc|.
    kin = gf.reconstruct(array, t, m)
    peak, tpk = gf.field(array, t, m, np.array([array.reference_point]))
    k = np.argmax(np.linalg.norm(kin.acc, axis=1))
    assert abs(peak[0] - np.linalg.norm(kin.acc[k])) < 1e-9 * peak[0]
    assert tpk[0] == t[k]
    # cfc_filter keeps the shape; DC gain 1.
    x = np.ones((500, 2)) * 3.0
    y = gf.cfc_filter(x, 10_000.0, 180)
    assert y.shape == x.shape and np.abs(y - 3.0).max() < 1e-9
    assert gf.cfc_filter(np.ones(500), 10_000.0, 60).shape == (500,)
    pd = pytest.importorskip("pandas")
    df = kin.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns[:15]) == ("t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,"
                                     "acc_x,acc_y,acc_z,acc_mag").split(",")


def test_help_is_useful():
    doc = gf.reconstruct.__doc__
    assert "fused" in doc and "omega0" in doc and "rad/s" in doc and "InputError" in doc
    assert "m/s²" in gf.read_data.__doc__ or "acceleration unit" in gf.read_data.__doc__


def test_diagnostics_flag_a_wrong_array_file():
    # A body tumbling with an oscillating rate, read by the right array file and by one whose
    # sensor s2 is turned by 3° about z: only the wrong file warns, and its quality exceeds 1.
    d = tetra()
    t = np.arange(2000) * 1e-4
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    omega = np.outer(20.0 + 30.0 * np.sin(20.0 * t), axis)
    alpha = np.outer(600.0 * np.cos(20.0 * t), axis)
    q = np.tile([0.0, 0.0, 9.80665], (len(t), 1)) + np.outer(np.sin(30.0 * t), [200.0, 0.0, 0.0])
    m = closed_form_readings(d, t, omega, alpha, q)
    good = gf.reconstruct(gf.Array.from_dict(d), t, m)
    diag = good.diagnostics
    assert diag["rigid"] and diag["warnings"] == [], diag
    assert diag["sign_evidence"] == "alpha"
    assert good.quality.max() <= 1.0
    c, s = np.cos(np.radians(3.0)), np.sin(np.radians(3.0))
    wrong = json.loads(json.dumps(d))
    wrong["sensors"][2]["axes"] = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]
    bad = gf.reconstruct(gf.Array.from_dict(wrong), t, m)
    diag = bad.diagnostics
    assert not diag["rigid"] and diag["figure"] > diag["figure_limit"], diag
    assert len(diag["warnings"]) == 1 and "sensor s2 does not fit the others" in diag["warnings"][0]
    assert diag["suspect"] == "s2"
    assert bad.quality[diag["worst_index"]] > 1.0


def test_iso_mme_output_reads_back_in_the_peer_library(tmp_path):
    # gyrofree's ISO-MME output (folder and zip) read by pyisomme, an independent reader: its
    # AV, AA and AC channels equal gyrofree's CSV output of the same record.
    import pyisomme
    array = FIXTURES / "isomme" / "dummy-head-array.json"
    data = FIXTURES / "isomme" / "dummy-head"
    csv = tmp_path / "k.csv"
    subprocess.run([cli(), "reconstruct", "--array", str(array), "--data", str(data), "--out", str(csv),
                    "--output-cfc", "180"], check=True, capture_output=True)
    header, rows = read_csv(csv)
    col = {name: rows[:, i] for i, name in enumerate(header)}
    for out in [tmp_path / "OUT.mme", tmp_path / "zipped" / "OUT.zip"]:
        out.parent.mkdir(exist_ok=True)
        subprocess.run([cli(), "reconstruct", "--array", str(array), "--data", str(data), "--out", str(out),
                        "--output-cfc", "180"], check=True, capture_output=True)
        test = pyisomme.Isomme().read(out)
        assert len(test.channels) == 12
        seen = set()
        for ch in test.channels:
            code = str(ch.code)
            assert code.startswith("11HEAD0000H3") and code.endswith("C"), code
            quantity = {"AV": "omega", "AA": "alpha", "AC": "acc"}[code[12:14]]
            direction = code[14]
            values = ch.data.to_numpy().ravel()
            if direction == "R":
                want = np.linalg.norm(np.column_stack([col[f"{quantity}_{a}"] for a in "xyz"]), axis=1)
            else:
                want = col[f"{quantity}_{direction.lower()}"]
            np.testing.assert_allclose(values, want, rtol=1e-14, atol=1e-14 * np.abs(want).max())
            np.testing.assert_allclose(ch.data.index.to_numpy(), col["t"], rtol=0, atol=1e-15)
            seen.add(code[12:15])
        assert len(seen) == 12


def test_read_data_takes_an_iso_mme_test():
    # The pyisomme-written fixture as folder and zip: the same (t, m) as its values in CSV, m in
    # the array's unit (m/s² here), to round-off of the implicit times.
    iso = gf.Array.from_json(FIXTURES / "isomme" / "dummy-head-array.json")
    csv = gf.Array.from_json(FIXTURES / "arrays" / "nine-accelerometer-3222.json")
    t_csv, m_csv = gf.read_data(csv, FIXTURES / "isomme" / "dummy-head.csv")
    for data in [FIXTURES / "isomme" / "dummy-head", FIXTURES / "isomme" / "dummy-head.zip"]:
        t, m = gf.read_data(iso, data)
        assert m.shape == m_csv.shape
        np.testing.assert_array_equal(m, m_csv)
        np.testing.assert_allclose(t, t_csv, rtol=0, atol=1e-15)
        kin = gf.reconstruct(iso, t, m)
        assert kin.diagnostics["warnings"] == []


def test_read_data_takes_a_dts_export_and_reconstructs_as_the_command_line(tmp_path):
    # The DTS sample (BOM, CRLF, channels Z, Y, X, deg/sec and g): gf.read_data gives the values
    # of its text in the array's units (g, deg/s), and gf.reconstruct of them equals
    # `gyrofree reconstruct` of the file.
    d = FIXTURES / "dts"
    array = gf.Array.from_json(d / "sample-6dx.array.json")
    t, m = gf.read_data(array, d / "sample-6dx.csv")
    lines = (d / "sample-6dx.csv").read_text(encoding="utf-8-sig").splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("Time,")) + 1
    rows = np.array([[float(x) for x in l.split(",") if x.strip()] for l in lines[start:] if l.strip()])
    np.testing.assert_array_equal(t, rows[:, 0])
    # Array columns: AC X, Y, Z (file columns 6, 5, 4), then AV X, Y, Z (3, 2, 1).
    np.testing.assert_allclose(m, rows[:, [6, 5, 4, 3, 2, 1]], rtol=1e-14, atol=1e-14)
    out = tmp_path / "k.csv"
    subprocess.run([cli(), "reconstruct", "--array", str(d / "sample-6dx.array.json"), "--data",
                    str(d / "sample-6dx.csv"), "--out", str(out)], check=True, capture_output=True)
    header, want = read_csv(out)
    kin = gf.reconstruct(array, t, m)
    np.testing.assert_allclose(kin.omega, want[:, 1:4], rtol=1e-12, atol=1e-12)


def _rotation(axis, angle):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = hat(a)
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def test_calibrate_recovers_a_gain_and_offset_and_equals_the_command_line(tmp_path):
    # Rest records of the tetra in nine orientations, exact gravity plus 0.01 m/s² noise; the
    # raw channel 0 reads 1.02 × its input + 0.3 m/s² (the truth the fit must find).
    spec = tetra()
    array = gf.Array.from_dict(spec)
    rng = np.random.default_rng(5)
    g = np.array([0.0, 0.0, 9.80665])
    turns = [([1, 0, 0], 0), ([1, 0, 0], np.pi), ([1, 0, 0], np.pi / 2), ([1, 0, 0], -np.pi / 2),
             ([0, 1, 0], np.pi / 2), ([0, 1, 0], -np.pi / 2), ([1, 1, 0], 0.7), ([0, 1, 1], 2.1),
             ([1, -1, 1], -1.3)]
    paths = []
    for i, (axis, angle) in enumerate(turns):
        f = _rotation(axis, angle).T @ g  # specific force of gravity in the body frame
        m = np.tile(np.tile(f, 4), (500, 1)) + rng.normal(0, 0.01, (500, 12))
        m[:, 0] = 1.02 * m[:, 0] + 0.3
        t = np.arange(500) / 1000.0
        p = tmp_path / f"rest{i}.csv"
        with open(p, "w") as fh:
            fh.write("t," + ",".join(array.channels) + "\n")
            for k in range(500):
                fh.write(f"{float(t[k])!r}," + ",".join(repr(float(x)) for x in m[k]) + "\n")
        paths.append(p)
    calibrated, report = gf.calibrate(array, static=paths)
    assert isinstance(calibrated, gf.Array)
    assert report["rest_poses"] == 9
    ch0 = report["channels"][0]
    assert abs(ch0["gain"] - 1.02) < 2e-3, ch0
    assert abs(ch0["offset"] - 0.3) < 0.02, ch0
    assert ch0["gain_std"] is not None and ch0["gain_std"] > 0
    for c in report["channels"][1:]:
        assert abs(c["gain"] - 1.0) < 2e-3 and abs(c["offset"]) < 0.02, c
    # Positions were not determined (no record with rotation): null, never NaN or 0.
    assert all(s["shift_mm"] is None for s in report["sensors"])
    assert any("position" in u for u in report["undetermined"])
    # The same files through the command line: the same report and the same array file.
    nominal = tmp_path / "nominal.json"
    nominal.write_text(json.dumps(spec))
    out = tmp_path / "cli.json"
    o = subprocess.run(
        [cli(), "calibrate", "--array", str(nominal), "--out", str(out), "--json", "--static"]
        + [str(p) for p in paths],
        capture_output=True, text=True,
    )
    assert o.returncode == 0, o.stderr
    assert json.loads(o.stdout) == report
    mine = tmp_path / "py.json"
    calibrated.to_json(mine)
    assert mine.read_text() == out.read_text()
    with pytest.raises(gf.InputError):
        gf.calibrate(array)
    with pytest.raises(gf.InputError):
        gf.calibrate(array, static=str(paths[0]))


def test_rate_channels_come_after_the_accelerometers_and_match_the_command_line(tmp_path):
    # A dummy head's CG triad and three rate sensors in deg/s (pyisomme's test, as a zip): m has
    # the accelerometer channels, then the rate channels in the array's rate_unit, and
    # gf.reconstruct gives the command line's kinematics bit for bit.
    array = gf.Array.from_json(str(FIXTURES / "arrays" / "dummy-cg-rates.json"))
    assert array.channels[3:] == array.rate_channels == [
        "11HEAD0000H3AVXA", "11HEAD0000H3AVYA", "11HEAD0000H3AVZA"]
    assert array.rate_scale == pytest.approx(np.pi / 180)
    data = FIXTURES / "isomme" / "dummy-rates.zip"
    t, m = gf.read_data(array, str(data))
    assert m.shape == (len(t), 6) and len(array) == 6
    csv = np.genfromtxt(FIXTURES / "isomme" / "dummy-rates.csv", delimiter=",", names=True)
    np.testing.assert_allclose(m[:, 3], csv["11HEAD0000H3AVXA"], rtol=1e-12, atol=1e-12)
    kin = gf.reconstruct(array, t, m)
    out = tmp_path / "k.csv"
    subprocess.run([cli(), "reconstruct", "--array", str(FIXTURES / "arrays" / "dummy-cg-rates.json"),
                    "--data", str(data), "--out", str(out)], check=True)
    ref = np.genfromtxt(out, delimiter=",", names=True)
    np.testing.assert_array_equal(kin.omega[:, 0], ref["omega_x"])
    np.testing.assert_array_equal(kin.acc[:, 2], ref["acc_z"])
    with pytest.raises(gf.InputError, match=r"6 channels \(3 accelerometer channels, then 3 rate channels\)"):
        gf.reconstruct(array, t, m[:, :3])


def test_prefiltered_readings_with_input_cfc_match_the_command_line(tmp_path):
    """Readings filtered before gyrofree sees them (here by gf.cfc_filter, as `gyrofree filter`
    does): declared with input_cfc, no rigid-consistency warning, and the numbers of
    `reconstruct --input-cfc` on the same filtered file."""
    d = demo_files(tmp_path)
    array = gf.Array.from_json(d / "array.json")
    t, m = gf.read_data(array, d / "data.csv")
    fs = 1.0 / (t[1] - t[0])
    filtered = tmp_path / "d60.csv"
    subprocess.run(
        [cli(), "filter", "--cfc", "60", "--data", str(d / "data.csv"), "--out", str(filtered)],
        check=True, capture_output=True,
    )
    _, m60 = gf.read_data(array, filtered)
    assert np.allclose(m60, gf.cfc_filter(m, fs, 60), rtol=0, atol=1e-9)
    out = tmp_path / "k60.csv"
    run = subprocess.run(
        [cli(), "reconstruct", "--array", str(d / "array.json"), "--data", str(filtered),
         "--out", str(out), "--input-cfc", "60", "--quality"],
        check=True, capture_output=True, text=True,
    )
    assert "does not fit" not in run.stderr
    kin = gf.reconstruct(array, t, m60, input_cfc=60)
    _, rows = read_csv(out)
    assert np.array_equal(rows[:, 1:4], kin.omega)
    assert np.array_equal(rows[:, 15], kin.quality)
    assert kin.diagnostics["input_filter"] == pytest.approx(60.0)
    assert not any("does not fit" in w for w in kin.diagnostics["warnings"])
    assert kin.quality.max() <= 1.0
    with pytest.raises(gf.InputError):
        gf.reconstruct(array, t, m60, input_cfc=100)


def test_uncertainty_matches_the_command_line(tmp_path):
    """reconstruct(..., uncertainty=True) gives the sd columns of `reconstruct --uncertainty`
    bit for bit; gf.metrics on it adds the `_sd` keys with the values and figures of
    `batch --uncertainty`; to_csv and to_pandas carry the columns; without it there are none."""
    d = demo_files(tmp_path)
    array = gf.Array.from_json(d / "array.json")
    t, m = gf.read_data(array, d / "data.csv")
    out = tmp_path / "k.csv"
    subprocess.run(
        [cli(), "reconstruct", "--array", str(d / "array.json"), "--data", str(d / "data.csv"),
         "--out", str(out), "--uncertainty"],
        check=True, capture_output=True,
    )
    header, rows = read_csv(out)
    assert header[-9:] == [f"{q}_{a}_sd" for q in ("omega", "alpha", "acc") for a in "xyz"]
    kin = gf.reconstruct(array, t, m, uncertainty=True)
    assert kin.omega_sd.shape == (len(t), 3)
    assert np.array_equal(rows[:, -9:-6], kin.omega_sd)
    assert np.array_equal(rows[:, -6:-3], kin.alpha_sd)
    assert np.array_equal(rows[:, -3:], kin.acc_sd)
    assert (kin.omega_sd > 0).all() and np.isfinite(kin.omega_sd).all()
    summary = tmp_path / "b.json"
    subprocess.run(
        [cli(), "batch", "--array", str(d / "array.json"), "--out", str(summary),
         "--uncertainty", str(d / "data.csv")],
        check=True, capture_output=True,
    )
    row = json.loads(summary.read_text())[0]
    got = gf.metrics(kin, array=array)
    for key in ("pla_g", "prv", "pra", "hic15", "hic36", "bric", "damage"):
        assert got[key + "_sd"] > 0
        assert got[key + "_sd"] == pytest.approx(row[key + "_sd"], rel=1e-12)
        assert got[key] == pytest.approx(row[key], rel=1e-12)
    plain = gf.reconstruct(array, t, m)
    assert plain.omega_sd is None
    assert "prv_sd" not in gf.metrics(plain, array=array)
    kin.to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_text().splitlines()[0].endswith("acc_z_sd")
    pd = pytest.importorskip("pandas")
    assert "omega_x_sd" in kin.to_pandas().columns and pd is not None


def test_check_names_the_turned_sensor_and_exclude_leaves_it_out():
    # The tumble of test_diagnostics_flag_a_wrong_array_file, read by a six-triad array whose
    # file turns sensor s2 by 4° about z: gf.check has FORMATS.md's keys, blames s2 with an
    # orientation fault near 4°, and with s2 excluded the record is consistent again.
    d = tetra()
    eye = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    d["sensors"].append({"name": "s4", "position": [0.03, 0.03, 0.0], "axes": eye})
    d["sensors"].append({"name": "s5", "position": [-0.02, 0.01, 0.04], "axes": eye})
    t = np.arange(2000) * 1e-4
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    omega = np.outer(20.0 + 30.0 * np.sin(20.0 * t), axis)
    alpha = np.outer(600.0 * np.cos(20.0 * t), axis)
    q = np.tile([0.0, 0.0, 9.80665], (len(t), 1)) + np.outer(np.sin(30.0 * t), [200.0, 0.0, 0.0])
    rng = np.random.default_rng(5)
    m = closed_form_readings(d, t, omega, alpha, q) + rng.normal(0.0, 0.05, (len(t), 18))
    c, s = np.cos(np.radians(4.0)), np.sin(np.radians(4.0))
    wrong = json.loads(json.dumps(d))
    wrong["sensors"][2]["axes"] = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]
    array = gf.Array.from_dict(wrong)
    report = gf.check(array, t, m)
    assert set(report) == {"record", "sensors"}
    assert set(report["record"]) == {"figure", "threshold", "verdict", "input_filter", "array"}
    assert report["record"]["verdict"] == "inconsistent" and report["record"]["array"] == "file"
    keys = {"name", "channels", "noise", "step", "saturated", "figure_without", "fault"}
    assert all(set(x) == keys for x in report["sensors"])
    s2 = next(x for x in report["sensors"] if x["name"] == "s2")
    assert s2["figure_without"] <= report["record"]["threshold"] < report["record"]["figure"]
    fault = s2["fault"]
    assert set(fault) == {"kind", "channel", "size", "sd", "unit", "axis"}
    assert fault["kind"] == "orientation" and fault["unit"] == "deg", fault
    assert abs(fault["size"] - 4.0) < 0.5, fault
    assert all(x["fault"] is None for x in report["sensors"] if x["name"] != "s2")
    kin = gf.reconstruct(array, t, m)
    assert kin.diagnostics["suspect"] == "s2"
    assert kin.diagnostics["warnings"][0].startswith("sensor s2 does not fit the others")
    kept = gf.reconstruct(array, t, m, exclude=["s2"])
    assert kept.diagnostics["rigid"] and kept.diagnostics["suspect"] is None
    assert gf.check(array, t, m, exclude="s2")["record"]["verdict"] == "consistent"
    with pytest.raises(gf.InputError, match="no sensor or channel"):
        gf.check(array, t, m, exclude=["s9"])


def test_design_is_the_command_line_design(tmp_path):
    # gf.design of the mouthguard fixture equals `gyrofree design --json` of it: the same
    # figures (FORMATS.md's keys) and the same array file, beating the built-in array.
    surface = FIXTURES / "surfaces" / "mouthguard.stl"
    start = gf.Array.from_json(MOUTHGUARD)
    array, figures = gf.design(surface, triads=4, start=start)
    keys = {"bound_omega", "bound_alpha", "start_bound_omega", "start_bound_alpha", "condition", "min_spacing_mm"}
    assert set(figures) == keys
    assert figures["bound_omega"] <= 0.8 * figures["start_bound_omega"]
    out = tmp_path / "cli.json"
    r = subprocess.run(
        [cli(), "design", "--surface", str(surface), "--triads", "4", "--start", str(MOUTHGUARD), "--out", str(out), "--json"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == figures
    mine = tmp_path / "py.json"
    array.to_json(mine)
    assert json.loads(mine.read_text()) == json.loads(out.read_text())
    # Points instead of a mesh, and the refusals.
    pts = np.array([[x, y, z] for x in (-0.03, 0.03) for y in (-0.03, 0.03) for z in (-0.03, 0.03)])
    _, f = gf.design(pts, triads=4)
    assert np.isfinite(f["bound_omega"]) and f["start_bound_omega"] is None
    with pytest.raises(gf.InputError, match="cannot determine"):
        gf.design(surface, triads=3)
    with pytest.raises(gf.InputError, match="one of triads= and single="):
        gf.design(surface)
    with pytest.raises(gf.InputError, match="not finite"):
        gf.design(np.array([[0.0, 0.0, np.nan]]), triads=4)


def test_an_array_files_gains_and_offsets_apply_once_to_raw_readings(tmp_path):
    # The closed-form spin-up read by a sensor whose channels read raw = gain · true + offset:
    # the array file that says so gives the true motion from the raw readings, through numpy
    # as through a data file (read_data gives the file's raw numbers back), and the same numbers
    # as the command line.
    d = tetra()
    t = np.arange(2000) * 1e-4
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    omega = np.outer(50.0 + 30.0 * np.sin(20.0 * t), axis)
    alpha = np.outer(600.0 * np.cos(20.0 * t), axis)
    q = np.tile([0.0, 0.0, 9.80665], (len(t), 1))
    true = closed_form_readings(d, t, omega, alpha, q)
    gains = [[1.02, 0.97, 1.05], [0.99, 1.03, 1.01], [1.04, 0.98, 0.96], [1.0, 1.06, 0.95]]
    offsets = [[0.3, -0.2, 0.5], [0.1, 0.0, -0.4], [-0.3, 0.2, 0.1], [0.6, -0.5, 0.2]]
    for s, g, o in zip(d["sensors"], gains, offsets):
        s["gain"], s["offset"] = g, o
    raw = true * np.ravel(gains) + np.ravel(offsets)
    array = gf.Array.from_dict(d)
    kin = gf.reconstruct(array, t, raw)
    assert np.abs(kin.omega - omega).max() < 1e-6 * np.abs(omega).max()
    # Read as raw it is off: the gains matter.
    plain = {**d, "sensors": [{k: v for k, v in s.items() if k not in ("gain", "offset")} for s in d["sensors"]]}
    off = gf.reconstruct(gf.Array.from_dict(plain), t, raw)
    assert np.abs(off.omega - omega).max() > 1e-2 * np.abs(omega).max()
    # A data file of the raw readings: read_data gives them back as they are written.
    data = tmp_path / "raw.csv"
    with open(data, "w") as fh:
        fh.write("t," + ",".join(array.channels) + "\n")
        for k in range(len(t)):
            fh.write(f"{float(t[k])!r}," + ",".join(repr(float(x)) for x in raw[k]) + "\n")
    t2, m2 = gf.read_data(array, data)
    assert np.array_equal(t2, t) and np.array_equal(m2, raw)
    # The command line on the file: the same ω as Python on the numbers.
    spec = tmp_path / "array.json"
    spec.write_text(json.dumps(d))
    out = tmp_path / "kin.csv"
    o = subprocess.run([cli(), "reconstruct", "--array", str(spec), "--data", str(data), "--out", str(out)],
                       capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    header, values = read_csv(out)
    cols = [header.index(c) for c in ("omega_x", "omega_y", "omega_z")]
    assert np.array_equal(values[:, cols], kin.omega)
    # gf.simulate gives what a calibrated array's sensors read raw, as the file simulate writes.
    sc = FIXTURES / "scenarios" / "helmet-impact.json"
    ts, ms, truth = gf.simulate(sc, array)
    sim = tmp_path / "sim.csv"
    o = subprocess.run([cli(), "simulate", "--scenario", str(sc), "--array", str(spec), "--data", str(sim)],
                       capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    t3, m3 = gf.read_data(array, sim)
    assert np.allclose(m3, ms, rtol=1e-12, atol=1e-12)
    back = gf.reconstruct(array, ts, ms)
    assert np.abs(back.omega - truth.omega).max() < 0.05 * np.abs(truth.omega).max()
