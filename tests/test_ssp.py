"""SSP 1.0: export and import of scenarios, libcosim running the export, and bad input."""
from __future__ import annotations

import dataclasses
import hashlib
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.errors import InputError
from cosim.libcosim_run import run_in_libcosim, run_ssp_in_libcosim
from cosim.master import run
from cosim.scenario import Scenario, from_dict
from cosim.ssp import SSD_NAME, _osp_seconds, export_ssp, import_ssp
from tests.closed_loop import compare_with_libcosim

RECORD = ["RotaryPendulum.theta", "RotaryPendulum.alpha", "RotaryPendulum.dtheta",
          "RotaryPendulum.dalpha", "MotorGearbox.tau"]


def motor_pendulum(fmu_paths, motor_step=None, pendulum_step=None, **experiment) -> Scenario:
    """The SRV02 motor driving the rotary pendulum released near hanging (alpha_0 = 3 rad)."""
    instances = {
        "MotorGearbox": {"fmu": str(fmu_paths["MotorGearbox"].resolve()),
                         "parameters": {"V": 2.0, "limit_voltage": True}},
        "RotaryPendulum": {"fmu": str(fmu_paths["RotaryPendulum"].resolve()),
                           "parameters": {"alpha_0": 3.0}},
    }
    for name, step in (("MotorGearbox", motor_step), ("RotaryPendulum", pendulum_step)):
        if step is not None:
            instances[name]["step"] = step
    return from_dict({
        "experiment": {"stop_time": 1.0, "step": 1e-3, "algorithm": "jacobi", **experiment},
        "instances": instances,
        "connections": [{"from": "MotorGearbox.tau", "to": "RotaryPendulum.tau"},
                        {"from": "RotaryPendulum.dtheta", "to": "MotorGearbox.omega"}],
        "record": {"variables": RECORD},
    })


def rich_scenario(fmu_paths) -> Scenario:
    """Everything the annotation must carry: steps, Gauss-Seidel, recording, a conversion,
    and one FMU file used by two instances."""
    return from_dict({
        "experiment": {"stop_time": 0.5, "step": 5e-4, "start_time": 0.25,
                       "algorithm": "gauss-seidel"},
        "instances": {
            "motor": {"fmu": str(fmu_paths["MotorGearbox"].resolve()), "step": 1e-3,
                      "parameters": {"V": -1.5, "Kg": 70.0, "limit_voltage": False}},
            "arm": {"fmu": str(fmu_paths["RotaryPendulum"].resolve()),
                    "parameters": {"alpha_0": 3.0, "theta_0": 0.1}},
            "twin": {"fmu": str(fmu_paths["RotaryPendulum"].resolve()), "step": 2e-3},
        },
        "connections": [{"from": "motor.tau", "to": "arm.tau", "factor": 0.5, "offset": 1e-3},
                        {"from": "arm.dtheta", "to": "motor.omega"},
                        {"from": "motor.tau", "to": "twin.tau_d"}],
        "record": {"interval": 2e-3, "variables": ["arm.theta", "twin.alpha", "motor.I_m"]},
    })


def without_paths(s: Scenario) -> Scenario:
    return dataclasses.replace(s, source="", instances=tuple(
        dataclasses.replace(i, fmu=Path(), member=None) for i in s.instances))


def sha(path: Path, member: str | None = None) -> str:
    if member is None:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    with zipfile.ZipFile(path) as z:
        return hashlib.sha256(z.read(member)).hexdigest()


def read_ssd(ssp: Path) -> str:
    with zipfile.ZipFile(ssp) as z:
        return z.read(SSD_NAME).decode()


def write_zip(path: Path, entries: dict[str, bytes | str]) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return path


def with_ssd(tmp_path: Path, source_ssp: Path, ssd: str, name: str = "edited.ssp") -> Path:
    """A copy of ``source_ssp`` with its SystemStructure.ssd replaced by ``ssd``."""
    with zipfile.ZipFile(source_ssp) as z:
        entries = {n: z.read(n) for n in z.namelist() if n != SSD_NAME}
    return write_zip(tmp_path / name, {SSD_NAME: ssd, **entries})


@pytest.fixture(scope="module")
def exported(fmu_paths, tmp_path_factory) -> Path:
    return export_ssp(motor_pendulum(fmu_paths), tmp_path_factory.mktemp("ssp") / "motor_pendulum.ssp")


# ------------------------------------------------------------------------------- round trip

def test_export_then_import_gives_the_same_scenario(fmu_paths, tmp_path):
    original = motor_pendulum(fmu_paths)
    ssp = export_ssp(original, tmp_path / "system.ssp")
    back = import_ssp(ssp)
    assert without_paths(back) == without_paths(original)
    assert back.source == str(ssp)
    for inst in back.instances:  # the FMUs are the archive's entries, byte for byte
        assert (inst.fmu, inst.member) == (ssp, f"resources/{inst.name}.fmu")
        assert sha(inst.fmu, inst.member) == sha(original.instance(inst.name).fmu)
    assert sorted(tmp_path.iterdir()) == [ssp]  # import extracted nothing beside the file


def test_round_trip_keeps_steps_algorithm_recording_and_conversions(fmu_paths, tmp_path):
    original = rich_scenario(fmu_paths)
    ssp = export_ssp(original, tmp_path / "rich.ssp")
    with zipfile.ZipFile(ssp) as z:  # one copy of the FMU shared by arm and twin
        assert sorted(n for n in z.namelist() if n.endswith(".fmu")) == [
            "resources/arm.fmu", "resources/motor.fmu"]
    back = import_ssp(ssp)
    assert without_paths(back) == without_paths(original)
    assert back.instance("arm").member == back.instance("twin").member == "resources/arm.fmu"
    for inst in back.instances:
        assert sha(inst.fmu, inst.member) == sha(original.instance(inst.name).fmu)
    assert back.connections[0].converts and not back.connections[1].converts
    assert isinstance(back.instance("motor").parameters["limit_voltage"], bool)


def test_reexport_of_an_imported_scenario_copies_the_members(fmu_paths, tmp_path):
    original = rich_scenario(fmu_paths)
    back = import_ssp(export_ssp(original, tmp_path / "first.ssp"))
    again = export_ssp(back, tmp_path / "second.ssp")
    with zipfile.ZipFile(again) as z:
        assert sorted(n for n in z.namelist() if n.endswith(".fmu")) == [
            "resources/arm.fmu", "resources/motor.fmu"]
    assert sha(again, "resources/motor.fmu") == sha(fmu_paths["MotorGearbox"])
    assert sha(again, "resources/arm.fmu") == sha(fmu_paths["RotaryPendulum"])
    assert without_paths(import_ssp(again)) == without_paths(original)


def test_planted_link_at_the_old_extraction_folder_is_ignored(exported, tmp_path):
    # the former import extracted to <name>.extracted beside the file and followed a link there
    ssp = tmp_path / "planted.ssp"
    ssp.write_bytes(exported.read_bytes())
    elsewhere = tmp_path / "attacker"
    elsewhere.mkdir()
    (tmp_path / "planted.extracted").symlink_to(elsewhere)
    s = import_ssp(ssp)
    assert run(dataclasses.replace(s, stop_time=0.01, record=("RotaryPendulum.alpha",))).data.size
    run_in_libcosim(dataclasses.replace(s, stop_time=0.01, record=("RotaryPendulum.alpha",)))
    assert list(elsewhere.iterdir()) == []


def test_imported_scenario_runs_like_the_original_in_our_master_and_libcosim(fmu_paths, tmp_path):
    original = motor_pendulum(fmu_paths, stop_time=0.2)
    back = import_ssp(export_ssp(original, tmp_path / "system.ssp"))
    ours, ours_back = run(original).data, run(back).data
    assert ours.dtype.names == ours_back.dtype.names
    assert all(np.array_equal(ours[n], ours_back[n]) for n in ours.dtype.names)
    assert np.ptp(ours["RotaryPendulum.alpha"]) > 1e-3  # it moved
    assert np.array_equal(run_in_libcosim(original), run_in_libcosim(back))
    assert sorted(tmp_path.iterdir()) == [tmp_path / "system.ssp"]


def test_bare_ssd_reads_fmus_relative_to_it(exported, tmp_path):
    with zipfile.ZipFile(exported) as z:
        z.extractall(tmp_path / "unpacked")
    s = import_ssp(tmp_path / "unpacked" / SSD_NAME)
    assert s.instance("RotaryPendulum").fmu == tmp_path / "unpacked" / "resources" / "RotaryPendulum.fmu"
    assert without_paths(s) == without_paths(import_ssp(exported))


# --------------------------------------------------------------------------- what is written

def test_exported_ssd_is_valid_ssp_1_0(fmu_paths, tmp_path):
    from fmpy.ssp import ssd as fmpy_ssd
    from lxml import etree

    ssp = export_ssp(rich_scenario(fmu_paths), tmp_path / "rich.ssp")
    schema_file = Path(fmpy_ssd.__file__).parent / "schema" / "SystemStructureDescription.xsd"
    schema = etree.XMLSchema(etree.parse(str(schema_file)))
    document = etree.fromstring(read_ssd(ssp).encode())
    assert schema.validate(document), schema.error_log
    # and a second, independent SSP reader (FMPy's) accepts the archive
    system = fmpy_ssd.read_ssd(str(ssp), validate=True).system
    assert sorted(e.name for e in system.elements) == ["arm", "motor", "twin"]


def test_exported_ssd_has_what_libcosim_reads(fmu_paths, tmp_path):
    from lxml import etree

    ssp = export_ssp(rich_scenario(fmu_paths), tmp_path / "rich.ssp")
    root = etree.fromstring(read_ssd(ssp).encode())
    ns = root.nsmap  # libcosim's parser matches these prefixes literally
    assert {p: ns[p] for p in ("ssd", "ssc", "ssv", "osp")} == {
        "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
        "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
        "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
        "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
    hints = {c.get("name"): c.find("ssd:Annotations/ssc:Annotation[@type='com.opensimulationplatform']"
                                   "/osp:StepSizeHint", ns)
             for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", ns)}
    assert hints["arm"] is None
    assert float(hints["motor"].get("value")) == 1e-3 and float(hints["twin"].get("value")) == 2e-3
    base = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/"
                     "osp:FixedStepAlgorithm", ns)
    assert float(base.get("baseStepSize")) == 5e-4
    motor = root.find("ssd:System/ssd:Elements/ssd:Component[@name='motor']", ns)
    kinds = {c.get("name"): (c.get("kind"), c[0].tag.split("}")[1], c[0].get("unit"))
             for c in motor.iterfind("ssd:Connectors/ssd:Connector", ns)}
    assert kinds == {"tau": ("output", "Real", "N.m"), "omega": ("input", "Real", "rad/s"),
                     "V": ("input", "Real", "V"), "Kg": ("parameter", "Real", None),
                     "limit_voltage": ("parameter", "Boolean", None)}
    conversion = root.find("ssd:System/ssd:Connections/ssd:Connection/ssc:LinearTransformation", ns)
    assert (conversion.get("factor"), conversion.get("offset")) == ("0.5", "0.001")


@pytest.mark.parametrize("seconds", [1e-3, 5e-4, 0.067103, 1.5e-5, 0.1, 0.3])
def test_osp_step_values_survive_libcosims_truncation_to_nanoseconds(seconds):
    # libcosim: duration_cast<nanoseconds>(duration<double>(s)) truncates s * 1e9
    assert int(float(_osp_seconds(seconds)) * 1e9) == round(seconds * 1e9)


def test_import_without_our_annotation_uses_osp_steps_or_the_defaults(exported, fmu_paths, tmp_path):
    ssd = read_ssd(export_ssp(motor_pendulum(fmu_paths, motor_step=2e-3, algorithm="gauss-seidel"),
                              tmp_path / "multi.ssp"))
    start = ssd.index('<ssc:Annotation type="org.uams-cosim.scenario">')
    end = ssd.index("</ssc:Annotation>", start)
    foreign = ssd[:start] + ssd[end + len("</ssc:Annotation>"):]
    s = import_ssp(with_ssd(tmp_path, exported, foreign, "foreign.ssp"), step=0.25)
    assert (s.step, s.instance("MotorGearbox").step, s.instance("RotaryPendulum").step) == (1e-3, 2e-3, None)
    assert s.algorithm == "jacobi" and s.record == () and s.record_interval is None
    # no annotation at all: the step argument, else 1 ms
    bare = foreign.split("<ssd:DefaultExperiment")[0] + '<ssd:DefaultExperiment stopTime="2.0"/>' \
        "</ssd:SystemStructureDescription>"
    for step, expected in ((4e-3, 4e-3), (None, 1e-3)):
        s = import_ssp(with_ssd(tmp_path, exported, bare.replace("<osp:StepSizeHint value=\"0.002\" />", ""),
                                "bare.ssp"), step=step)
        assert (s.step, s.stop_time, s.algorithm) == (expected, 2.0, "jacobi")


def test_import_takes_the_direction_of_a_connection_from_the_connector_kinds(exported, tmp_path):
    ssd = read_ssd(exported).replace(
        '<ssd:Connection startElement="MotorGearbox" startConnector="tau" endElement="RotaryPendulum" '
        'endConnector="tau" />',
        '<ssd:Connection startElement="RotaryPendulum" startConnector="tau" endElement="MotorGearbox" '
        'endConnector="tau" />')
    s = import_ssp(with_ssd(tmp_path, exported, ssd, "reversed.ssp"))
    assert s.connections == import_ssp(exported).connections


# ------------------------------------------------------------------------------- libcosim

def _compare(fmu_paths, tmp_path, stop_time=1.0, **steps):
    scenario = motor_pendulum(fmu_paths, stop_time=stop_time, **steps)
    ours, theirs = compare_with_libcosim(scenario, tmp_path / "system.ssp")
    assert ours.shape == (round(stop_time / 1e-3), 1 + len(RECORD))
    return ours, theirs


def test_libcosim_runs_the_export_like_our_jacobi_master(fmu_paths, tmp_path):
    ours, theirs = _compare(fmu_paths, tmp_path)
    assert np.max(np.abs(ours - theirs)) < 1e-9
    assert np.ptp(theirs[:, 2]) > 0.01 and np.ptp(theirs[:, 5]) > 1e-3  # it moved: alpha, tau
    # Not bit-identical, and why: libcosim hands fmi2DoStep the step size double(t + h) -
    # double(t) of its nanosecond clock, which first differs from h = 1 ms on the step from
    # 8 ms to 9 ms. Up to there the two runs agree bit for bit (same initialisation, same
    # transfers); after it, by rounding only.
    h_libcosim = [((k + 1) * 10**6) / 1e9 - (k * 10**6) / 1e9 for k in range(1000)]
    first_inexact = next(k for k, h in enumerate(h_libcosim) if h != 1e-3)
    assert first_inexact == 8
    assert np.array_equal(ours[:first_inexact, 1:], theirs[:first_inexact, 1:])
    assert np.max(np.abs(ours[:, 1:] - theirs[:, 1:])) < 1e-13


@pytest.mark.parametrize("steps", [{"motor_step": 2e-3}, {"pendulum_step": 2e-3},
                                   {"motor_step": 2e-3, "pendulum_step": 4e-3}])
def test_libcosim_honours_the_step_size_hints(fmu_paths, tmp_path, steps):
    ours, theirs = _compare(fmu_paths, tmp_path, **steps)
    assert np.max(np.abs(ours - theirs)) < 1e-9
    if "pendulum_step" in steps:  # libcosim really steps the pendulum every m base steps:
        m = round(steps["pendulum_step"] / 1e-3)  # its outputs change only at t = j m h
        changed = np.nonzero(np.diff(theirs[:, 1]))[0] + 1
        assert len(changed) == len(theirs) // m
        assert np.all(np.round(theirs[changed, 0] / 1e-3) % m == 0)


def test_libcosim_transfers_between_unrelated_rates_only_at_their_lcm(fmu_paths, tmp_path):
    # motor every 2 ms, pendulum every 3 ms: libcosim moves values between them only every
    # lcm = 6 ms, our master whenever the target steps; equal up to the first 6 ms, then not
    # (0.996 s: a whole number of both instances' steps)
    ours, theirs = _compare(fmu_paths, tmp_path, stop_time=0.996, motor_step=2e-3, pendulum_step=3e-3)
    first = int(np.argmax(np.max(np.abs(ours - theirs)[:, 1:], axis=1) > 1e-9))
    assert first == 5  # the row at t = 6 ms
    assert np.max(np.abs(ours[:first] - theirs[:first])) < 1e-9


def test_libcosim_runner_rejects_bad_input_naming_the_file(exported, tmp_path):
    with pytest.raises(InputError, match=r"motor_pendulum\.ssp.*nanoseconds"):
        run_ssp_in_libcosim(exported, 1e-3 / 3, 1.0, [])
    with pytest.raises(InputError, match=r"motor_pendulum\.ssp: record RotaryPendulum\.beta"):
        run_ssp_in_libcosim(exported, 1e-3, 0.01, [("RotaryPendulum", "beta")])
    bad = with_ssd(tmp_path, exported, read_ssd(exported).replace('startConnector="tau"',
                                                                  'startConnector="torque"'))
    with pytest.raises(InputError, match=r"edited\.ssp: libcosim could not load it: .*torque"):
        run_ssp_in_libcosim(bad, 1e-3, 0.01, [])


# ------------------------------------------------------------------------------- bad input

def _raises(path: Path, pattern: str, **kwargs):
    with pytest.raises(InputError) as info:
        import_ssp(path, **kwargs)
    message = str(info.value)
    assert str(path) in message, message
    assert re.search(pattern, message), message
    return message


def test_malformed_xml_in_an_ssp(exported, tmp_path):
    bad = with_ssd(tmp_path, exported, read_ssd(exported)[:-40], "cut.ssp")
    _raises(bad, r"SystemStructure\.ssd: malformed XML")


def test_malformed_bare_ssd(tmp_path):
    ssd = tmp_path / "broken.ssd"
    ssd.write_text("<ssd:SystemStructureDescription xmlns:ssd='x'><unclosed>")
    _raises(ssd, "malformed XML")


def test_wrong_root_element(exported, tmp_path):
    bad = with_ssd(tmp_path, exported, "<?xml version='1.0'?><fmiModelDescription/>", "root.ssp")
    _raises(bad, "expected ssd:SystemStructureDescription")


def test_missing_system_structure(tmp_path):
    _raises(write_zip(tmp_path / "empty.ssp", {"resources/readme.txt": "no ssd here"}),
            r"no SystemStructure\.ssd")


def test_not_a_zip(tmp_path):
    bad = tmp_path / "text.ssp"
    bad.write_text("not a zip")
    _raises(bad, "expected a zip file")


@pytest.mark.parametrize("entry", ["../escaped.txt", "/tmp/escaped_absolute.txt",
                                   "resources/../../escaped.txt", "C:/escaped.txt"])
def test_zip_entry_escaping_the_extraction_folder(exported, tmp_path, entry):
    bad = write_zip(tmp_path / "evil.ssp", {SSD_NAME: read_ssd(exported), entry: "payload"})
    _raises(bad, "would escape the extraction folder")
    assert not (tmp_path / "escaped.txt").exists() and not (tmp_path / "evil.extracted").exists()


@pytest.mark.parametrize("attr, value, pattern", [
    ("startElement", "Nobody", r"unknown startElement 'Nobody'; expected one of the components "
                               r"MotorGearbox, RotaryPendulum"),
    ("endElement", "Ghost", "unknown endElement 'Ghost'"),
    ("startConnector", "torque", r"component MotorGearbox has no connector 'torque'; its "
                                 r"connectors are tau, omega, V, limit_voltage"),
    ("endConnector", "dalpha", "component RotaryPendulum has no connector 'dalpha'"),
])
def test_connection_to_an_unknown_element_or_connector(exported, tmp_path, attr, value, pattern):
    ssd = read_ssd(exported)
    old = {"startElement": 'startElement="MotorGearbox"', "endElement": 'endElement="RotaryPendulum"',
           "startConnector": 'startConnector="tau"', "endConnector": 'endConnector="tau"'}[attr]
    ssd = ssd.replace(old, f'{attr}="{value}"', 1)
    _raises(with_ssd(tmp_path, exported, ssd, "unknown.ssp"), "connection 1 .*" + pattern)


def test_connection_to_the_systems_own_connector(exported, tmp_path):
    ssd = read_ssd(exported).replace('startElement="MotorGearbox" ', "", 1)
    _raises(with_ssd(tmp_path, exported, ssd, "system.ssp"), "no startElement")


def test_component_source_missing_or_outside_the_archive(exported, tmp_path):
    ssd = read_ssd(exported)
    _raises(with_ssd(tmp_path, exported, ssd.replace("resources/MotorGearbox.fmu", "resources/Gone.fmu"),
                     "gone.ssp"), r"component MotorGearbox: source 'resources/Gone\.fmu': file .* not found")
    _raises(with_ssd(tmp_path, exported, ssd.replace("resources/MotorGearbox.fmu", "../MotorGearbox.fmu"),
                     "outside.ssp"), "points outside the archive")


def test_bad_numbers_and_unsupported_content(exported, tmp_path):
    ssd = read_ssd(exported)
    _raises(with_ssd(tmp_path, exported, ssd.replace('value="3.0"', 'value="three"'), "nan.ssp"),
            r"parameter alpha_0: value='three': expected a number")
    _raises(with_ssd(tmp_path, exported, ssd.replace('stopTime="1.0"', 'stopTime="-1"'), "stop.ssp"),
            "stop_time")
    dictionary = ssd.replace("<ssd:Elements>", '<ssd:Elements><ssd:SignalDictionaryReference '
                             'name="signals" dictionary="d"/>', 1)
    _raises(with_ssd(tmp_path, exported, dictionary, "dictionary.ssp"),
            r"element 'signals' is .*SignalDictionaryReference; only ssd:Component \(FMUs\) and "
            "ssd:System are supported")


def test_missing_file(tmp_path):
    _raises(tmp_path / "absent.ssp", "not found")


def test_export_rejects_bad_targets_and_unknown_variables(fmu_paths, tmp_path):
    with pytest.raises(InputError, match=r"system\.zip: expected a file name ending in \.ssp"):
        export_ssp(motor_pendulum(fmu_paths), tmp_path / "system.zip")
    s = motor_pendulum(fmu_paths).with_overrides(parameters={"RotaryPendulum.alpha_zero": 1.0})
    with pytest.raises(InputError, match=r"RotaryPendulum\.fmu: FMU RotaryPendulum has no variable 'alpha_zero'"):
        export_ssp(s, tmp_path / "typo.ssp")
    assert not (tmp_path / "typo.ssp").exists() and not list(tmp_path.glob("*.partial"))
    with pytest.raises(InputError, match="is Boolean; expected true or false"):
        export_ssp(motor_pendulum(fmu_paths).with_overrides(
            parameters={"MotorGearbox.limit_voltage": 1.0}), tmp_path / "bool.ssp")
