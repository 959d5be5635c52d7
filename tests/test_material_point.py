"""Tests of the material-point driver (model/constitutive/material_point.py)."""
import io
import math

import numpy as np
import pytest

from model.constitutive.material import ELASTIC, MohrCoulomb
from model.constitutive.material_point import StrainPathError, read_strain_path, run_strain_path, write_stress_csv

E, NU = 1000.0, 0.3


def principal(s):
    T = np.zeros((s.shape[0], 3, 3))
    T[:, 0, 0], T[:, 1, 1], T[:, 2, 2] = s[:, 0], s[:, 1], s[:, 2]
    T[:, 0, 1] = T[:, 1, 0] = s[:, 3]
    return np.linalg.eigvalsh(T)[:, ::-1]


def test_elastic_path_matches_C_strain():
    mat = MohrCoulomb(E, NU, 1e6, 30.0, 30.0)  # huge cohesion: stays elastic
    t = np.linspace(0.0, 1.0, 25)[1:, None]
    strains = t * np.array([-1e-3, 4e-4, 2e-4, 3e-4]) + np.sin(7 * t) * np.array([2e-4, -1e-4, 0.0, 1e-4])
    stresses = run_strain_path(mat, strains)
    np.testing.assert_allclose(stresses, strains @ mat.elastic_stiffness().T, rtol=0, atol=1e-13)
    assert np.all(mat.yield_function(stresses) < 0)


@pytest.mark.parametrize("phi", [25.0, 35.0])
def test_compression_path_reaches_limiting_ratio(phi):
    """c = 0 plane strain: axial shortening with lateral extension (volume decreasing)."""
    mat = MohrCoulomb(E, NU, 0.0, phi, phi)
    t = np.linspace(0.0, 1.0, 11)[1:, None]
    confine = t * np.array([-1e-3, -1e-3, 0.0, 0.0])  # in-plane isotropic compression first
    t = np.linspace(0.0, 1.0, 101)[1:, None]
    strains = np.vstack([confine, confine[-1] + t * np.array([-1e-2, 4e-3, 0.0, 0.0])])
    stresses = run_strain_path(mat, strains)
    w = principal(stresses)
    assert np.all(w < 0)  # compressive throughout
    ratio = w[:, 2] / w[:, 0]  # major compressive magnitude over minor
    s = math.sin(math.radians(phi))
    limit = (1 + s) / (1 - s)
    assert np.all(ratio <= limit * (1 + 1e-12))
    # the first increment is elastic and strictly inside the surface
    np.testing.assert_allclose(stresses[0], mat.elastic_stiffness() @ strains[0], rtol=1e-14)
    assert ratio[0] < 0.99 * limit
    np.testing.assert_allclose(ratio[-20:], limit, rtol=1e-10)
    f = mat.yield_function(stresses)
    assert np.all(f <= 1e-10 * np.abs(w).max())


def test_path_dependence_and_elastic_unloading():
    mat = MohrCoulomb(E, NU, 1.0, 30.0, 10.0)
    C = mat.elastic_stiffness()
    load = np.linspace(0, 1, 21)[1:, None] * np.array([-2e-2, 1e-2, 0.0, 5e-3])
    unload = load[-1] - np.linspace(0, 1, 6)[1:, None] * np.array([-4e-3, 2e-3, 0.0, 1e-3])
    strains = np.vstack([load, unload])
    stresses = run_strain_path(mat, strains)
    # plastic at the end of loading
    assert mat.return_map(stresses[18] + C @ (strains[19] - strains[18])).return_type[0] != ELASTIC
    assert abs(mat.yield_function(stresses[19:20])[0]) <= 1e-12 * np.abs(stresses[19]).max()
    # unloading branch is elastic: stress increments = C strain increments
    d_sig = np.diff(stresses[19:], axis=0)
    d_eps = np.diff(strains[19:], axis=0)
    np.testing.assert_allclose(d_sig, d_eps @ C.T, rtol=0, atol=1e-12 * np.abs(stresses).max())
    assert np.all(mat.yield_function(stresses[20:]) < 0)
    # path dependence: the same final strain in one step gives another stress
    direct = run_strain_path(mat, strains[-1:])
    assert np.abs(direct[0] - stresses[-1]).max() > 1e-3 * np.abs(stresses[-1]).max()
    # and the incremental result is not the elastic one
    assert np.abs(stresses[-1] - C @ strains[-1]).max() > 0.1 * np.abs(stresses[-1]).max()


def test_run_strain_path_checks_shape():
    mat = MohrCoulomb(E, NU, 1.0, 30.0, 30.0)
    with pytest.raises(ValueError):
        run_strain_path(mat, np.zeros((3, 3)))
    with pytest.raises(ValueError):
        run_strain_path(mat, np.array([[0.0, np.inf, 0.0, 0.0]]))


def test_read_strain_path_ok(tmp_path):
    p = tmp_path / "path.csv"
    p.write_text(" exx , eyy,ezz ,exy\n1e-3,2e-3,0,-4.5e-4\n\n  -1, 2.5 ,0.0, 3\n")
    a = read_strain_path(p)
    np.testing.assert_array_equal(a, [[1e-3, 2e-3, 0.0, -4.5e-4], [-1.0, 2.5, 0.0, 3.0]])
    assert a.shape == (2, 4) and a.dtype == float
    # str path and CRLF line endings too
    q = tmp_path / "crlf.csv"
    q.write_bytes(b"exx,eyy,ezz,exy\r\n0,0,0,1\r\n")
    np.testing.assert_array_equal(read_strain_path(str(q)), [[0, 0, 0, 1]])


@pytest.mark.parametrize(
    "content, line, words",
    [
        ("", 1, "empty"),
        ("\n  \n", 1, "empty"),
        ("exx,eyy,exy,ezz\n0,0,0,0\n", 1, "header"),
        ("exx,eyy,ezz\n0,0,0\n", 1, "header"),
        ("sxx,syy,szz,sxy\n0,0,0,0\n", 1, "header"),
        ("0,0,0,0\n", 1, "header"),
        ("exx,eyy,ezz,exy\n", 2, "no strain rows"),
        ("exx,eyy,ezz,exy\n0,0,0,0\n1,abc,0,0\n", 3, "eyy"),
        ("exx,eyy,ezz,exy\n0,0,0,0\n1,,0,0\n", 3, "not a number"),
        ("exx,eyy,ezz,exy\n0,0,nan,0\n", 2, "not finite"),
        ("exx,eyy,ezz,exy\n0,0,0,-inf\n", 2, "not finite"),
        ("exx,eyy,ezz,exy\n0,0,0\n", 2, "expected 4"),
        ("exx,eyy,ezz,exy\n0,0,0,0,0\n", 2, "expected 4"),
        ("exx,eyy,ezz,exy\n\n0,0,0,0\n0;0;0;0\n", 4, "expected 4"),
    ],
)
def test_read_strain_path_errors(tmp_path, content, line, words):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    with pytest.raises(StrainPathError) as info:
        read_strain_path(p)
    msg = str(info.value)
    assert "\n" not in msg
    assert str(p) in msg
    assert f"line {line}:" in msg
    assert words in msg


def test_read_strain_path_missing_file_and_directory(tmp_path):
    with pytest.raises(StrainPathError, match="not found"):
        read_strain_path(tmp_path / "nope.csv")
    with pytest.raises(StrainPathError, match="directory"):
        read_strain_path(tmp_path)
    b = tmp_path / "bin.csv"
    b.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(StrainPathError, match="UTF-8"):
        read_strain_path(b)
    assert issubclass(StrainPathError, ValueError)


def test_write_stress_csv_round_trip(tmp_path):
    s = np.array([[1.0 / 3.0, -2e-17, 1e300, -0.1], [0.0, -0.0, 5.0, 123456789.123456789]])
    buf = io.StringIO()
    write_stress_csv(s, buf)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "sxx,syy,szz,sxy"
    assert len(lines) == 3
    back = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    np.testing.assert_array_equal(back, s)  # %.17g round-trips exactly
    assert lines[1].split(",")[0] == "%.17g" % (1.0 / 3.0)
    with pytest.raises(ValueError):
        write_stress_csv(np.zeros(4), io.StringIO())


def test_end_to_end_file_to_csv(tmp_path):
    mat = MohrCoulomb(E, NU, 0.0, 30.0, 30.0)
    p = tmp_path / "p.csv"
    p.write_text("exx,eyy,ezz,exy\n-1e-3,0,0,0\n-2e-3,1e-3,0,2e-4\n")
    out = io.StringIO()
    write_stress_csv(run_strain_path(mat, read_strain_path(p)), out)
    rows = out.getvalue().splitlines()
    assert len(rows) == 3
    first = np.array([float(v) for v in rows[1].split(",")])
    np.testing.assert_allclose(first, mat.elastic_stiffness() @ [-1e-3, 0, 0, 0], rtol=1e-15)
