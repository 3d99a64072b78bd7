"""The archives and their model descriptions, as an importer sees them before
simulating anything (docs/fmu.md, "Identity"; docs/model.md, "Parameters").
The tests that take `archive` run on both archives, FMI 2.0 and FMI 3.0; the
FMI 3.0 archive's own contents are in test_fmi3_archive.py."""

import zipfile

import pytest

import fmpy
from fmpy.validation import validate_fmu

#: docs/model.md's parameter table, typed in from docs/model.md (not read from the
#: FMU), plus docs/fmu.md's tyreModel default and docs/model.md's w_idle and v_blend.
MODEL_MD_DEFAULTS = {
    "m": 1239.0, "g": 9.81, "l_f": 1.19016, "l_r": 1.37484, "e_SP": 0.5,
    "R": 0.302, "I_zz": 1752.0, "i_L": 21.1, "c_w": 0.3, "rho": 1.249512,
    "A": 1.4378946874, "c_y": 0.3,
    "i_g1": 3.91, "i_g2": 2.002, "i_g3": 1.33, "i_g4": 1.0, "i_g5": 0.805,
    "i_t": 3.91,
    "B_f": 10.96, "C_f": 1.3, "D_f": 4560.4, "E_f": -0.5,
    "B_r": 12.67, "C_r": 1.3, "D_r": 3947.81, "E_r": -0.5,
    "cAT1_f": 2165.886, "cAT2_f": 30.0, "cAT1_r": 2167.479, "cAT2_r": 30.0,
    "f_R0": 0.009, "f_R1": 0.002, "f_R4": 0.0003,
    "w_idle": 83.7758, "v_blend": 1.0, "tyreModel": 2,
}


def test_fmpy_validation_finds_no_problems(archive):
    problems = validate_fmu(archive.path)
    assert problems == []


#: docs/fmu.md, "Platforms": the binaries of the archive.
BINARIES = ("binaries/linux64/SingleTrack.so",
            "binaries/win64/SingleTrack.dll",
            "binaries/darwin64/SingleTrack.dylib")


def test_archive_holds_model_description_binaries_and_documentation(fmu_path):
    with zipfile.ZipFile(fmu_path) as zipped:
        names = set(zipped.namelist())
    for required in ("modelDescription.xml", *BINARIES, "documentation/index.html"):
        assert required in names, f"{required} missing from {sorted(names)}"
    assert {name for name in names if name.startswith("binaries/")} == set(BINARIES)


def test_fmpy_lists_the_three_platforms(fmu_path):
    assert sorted(fmpy.supported_platforms(fmu_path)) == ["darwin64", "linux64", "win64"]
    # What `fmpy info` prints.
    from fmpy.util import fmu_info
    assert "Platforms          darwin64, linux64, win64" in fmu_info(fmu_path)


def test_default_experiment_is_ten_seconds_at_tolerance_1e_6(archive):
    experiment = archive.model_description.defaultExperiment
    assert float(experiment.startTime) == 0.0
    assert float(experiment.stopTime) == 10.0
    assert float(experiment.tolerance) == 1e-6
    assert float(experiment.stepSize) == 0.001


def test_parameter_defaults_are_model_md_table(params):
    assert set(params) == set(MODEL_MD_DEFAULTS)
    for name, expected in MODEL_MD_DEFAULTS.items():
        assert params[name] == pytest.approx(expected, rel=1e-15), name


def test_tyre_model_is_an_integer_parameter_with_its_codes_named(model_description, variables):
    # libcosim ignores FMI 2.0 Enumeration variables: a master must be able
    # to set every parameter through fmi2SetInteger or fmi2SetReal.
    assert [v.name for v in model_description.modelVariables if v.type == "Enumeration"] == []
    tyre = variables["tyreModel"]
    assert (tyre.type, tyre.valueReference, tyre.causality, tyre.variability) == \
        ("Integer", 200, "parameter", "fixed")
    assert (int(tyre.start), int(tyre.min), int(tyre.max)) == (2, 1, 2)
    assert "1 = AT" in tyre.description and "2 = Pacejka" in tyre.description


def test_at_coefficients_give_the_pacejka_cornering_stiffness(params):
    # docs/model.md: cAT1 = B*C*D/30 on each axle, so both tyre models have the same
    # cornering stiffness; the table rounds cAT1 to 1 mN.
    for axle in ("f", "r"):
        bcd = params[f"B_{axle}"] * params[f"C_{axle}"] * params[f"D_{axle}"]
        at = params[f"cAT1_{axle}"] * params[f"cAT2_{axle}"]
        assert at == pytest.approx(bcd, abs=30 * 0.5e-3), axle


def test_model_description_from_fmu_equals_interface_file(fmu_path):
    # The archive's modelDescription.xml is the interface the repository
    # declares (modelDescription/modelDescription.xml), not a regenerated one.
    import pathlib
    interface = pathlib.Path(__file__).resolve().parents[2] / "modelDescription" / "modelDescription.xml"
    shipped = fmpy.read_model_description(fmu_path)
    declared = fmpy.read_model_description(str(interface))
    assert shipped.guid == declared.guid
    as_tuples = lambda md: [(v.name, v.valueReference, v.type, v.causality, v.variability, v.start)
                            for v in md.modelVariables]
    assert as_tuples(shipped) == as_tuples(declared)


def test_model_description_names_author_version_license_and_the_commits_date(archive):
    """fmpy shows this metadata; the date is the packed commit's (or
    SOURCE_DATE_EPOCH's), so the same commit always packs the same bytes."""
    import datetime
    import os
    import pathlib
    import subprocess
    import tomllib

    root = pathlib.Path(__file__).resolve().parents[2]
    md = archive.model_description
    cargo = tomllib.loads((root / "Cargo.toml").read_text())
    assert md.version == cargo["package"]["version"]
    assert md.license == cargo["workspace"]["package"]["license"]
    assert md.author and md.copyright and md.generationTool
    epoch = os.environ.get("SOURCE_DATE_EPOCH") or subprocess.run(
        ["git", "log", "-1", "--format=%ct"], cwd=root, check=True,
        capture_output=True, text=True).stdout
    expected = datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc)
    assert md.generationDateAndTime == expected.strftime("%Y-%m-%dT%H:%M:%SZ")
    # Nowhere else: the source leaves the date to the packaging.
    assert "generationDateAndTime" not in (root / "modelDescription" / "modelDescription.xml").read_text()
