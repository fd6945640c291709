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
from cosim.interop.libcosim import run_in_libcosim, run_ssp_in_libcosim
from cosim.master import run
from cosim.scenario import Scenario, from_dict
from cosim.interop.ssp import _osp_seconds, export_ssp
from cosim.interop.ssp_format import SSD_NAME
from cosim.interop.ssp_import import import_ssp
from tests.closed_loop import X0, compare_with_libcosim, pendubot_loop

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
    ssv_schema = etree.XMLSchema(etree.parse(str(schema_file.with_name("SystemStructureParameterValues.xsd"))))
    with zipfile.ZipFile(ssp) as z:
        ssv = etree.fromstring(z.read("resources/start-values.ssv"))
    assert ssv_schema.validate(ssv), ssv_schema.error_log
    # and a second, independent SSP reader (FMPy's) accepts the archive and its .ssv
    system = fmpy_ssd.read_ssd(str(ssp), validate=True).system
    assert sorted(e.name for e in system.elements) == ["arm", "motor", "twin"]


def test_start_values_are_one_set_named_start_values_on_the_system_and_in_each_component(fmu_paths, tmp_path):
    from lxml import etree

    ssp = export_ssp(rich_scenario(fmu_paths), tmp_path / "rich.ssp")
    root = etree.fromstring(read_ssd(ssp).encode())
    ns = root.nsmap
    system_binding = root.find("ssd:System/ssd:ParameterBindings/ssd:ParameterBinding", ns)
    assert system_binding.get("source") == "resources/start-values.ssv"

    def values(pset):
        return {p.get("name"): p[0].get("value") for p in pset.iterfind("ssv:Parameters/ssv:Parameter", ns)}

    with zipfile.ZipFile(ssp) as z:
        system_set = etree.fromstring(z.read("resources/start-values.ssv"))
    assert system_set.get("name") == "start-values"
    assert values(system_set) == {"motor.V": "-1.5", "motor.Kg": "70.0", "motor.limit_voltage": "false",
                                  "arm.alpha_0": "3.0", "arm.theta_0": "0.1"}
    sets = {c.get("name"): c.find("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/"
                                  "ssv:ParameterSet", ns)
            for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", ns)}
    assert sets["twin"] is None  # no start values, no binding
    assert {sets["motor"].get("name"), sets["arm"].get("name")} == {"start-values"}
    assert values(sets["motor"]) == {"V": "-1.5", "Kg": "70.0", "limit_voltage": "false"}
    assert values(sets["arm"]) == {"alpha_0": "3.0", "theta_0": "0.1"}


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


# ------------------------------------------------------------------------ start and stop time

def _experiment(ssd: str, attributes: str) -> str:
    return re.sub(r'<ssd:DefaultExperiment [^>]*>', f"<ssd:DefaultExperiment {attributes}>", ssd, count=1)


def test_start_time_without_stop_time_takes_the_given_stop_time_or_one_second_more(exported, tmp_path):
    late = with_ssd(tmp_path, exported, _experiment(read_ssd(exported), 'startTime="5"'), "late.ssp")
    s = import_ssp(late, stop_time=5.02)
    assert (s.start_time, s.stop_time) == (5.0, 5.02)
    assert (import_ssp(late).start_time, import_ssp(late).stop_time) == (5.0, 6.0)
    data = run(dataclasses.replace(s, record=("RotaryPendulum.alpha",))).data
    assert data["time"][0] == 5.0 and len(data) == 21
    both = with_ssd(tmp_path, exported, _experiment(read_ssd(exported), 'startTime="5" stopTime="8"'),
                    "both.ssp")
    assert import_ssp(both, stop_time=5.02).stop_time == 8.0  # the file's own stop time is kept
    _raises(late, r"stop_time 4\.0 must exceed start_time 5\.0", stop_time=4.0)


# ---------------------------------------------------------------------------- nested systems

NESTED = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" name="nested" version="1.0">
  <ssd:System name="top">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="outer"><ssv:Parameters>
        <ssv:Parameter name="arm.RotaryPendulum.alpha_0"><ssv:Real value="3.0"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="MotorGearbox" source="resources/MotorGearbox.fmu">
        <ssd:Connectors>
          <ssd:Connector name="tau" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="omega" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="motor"><ssv:Parameters>
            <ssv:Parameter name="V"><ssv:Real value="2.0"/></ssv:Parameter>
            <ssv:Parameter name="limit_voltage"><ssv:Boolean value="true"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:System name="arm">
        <ssd:Connectors>
          <ssd:Connector name="torque" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="rate" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Elements>
          <ssd:Component name="RotaryPendulum" source="resources/RotaryPendulum.fmu">
            <ssd:Connectors>
              <ssd:Connector name="tau" kind="input"><ssc:Real/></ssd:Connector>
              <ssd:Connector name="dtheta" kind="output"><ssc:Real/></ssd:Connector>
            </ssd:Connectors>
            <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="inner"><ssv:Parameters>
                <ssv:Parameter name="alpha_0"><ssv:Real value="1.0"/></ssv:Parameter>
              </ssv:Parameters></ssv:ParameterSet>
            </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
          </ssd:Component>
        </ssd:Elements>
        <ssd:Connections>
          INNER_IN
          <ssd:Connection startElement="RotaryPendulum" startConnector="dtheta" endConnector="rate"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="MotorGearbox" startConnector="tau" endElement="arm" endConnector="torque">
        <ssc:LinearTransformation factor="2.0" offset="0.0"/>
      </ssd:Connection>
      <ssd:Connection startElement="arm" startConnector="rate" endElement="MotorGearbox" endConnector="omega"/>
      EXTRA
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.2"/>
</ssd:SystemStructureDescription>
"""
INNER_IN = ('<ssd:Connection startConnector="torque" endElement="RotaryPendulum" endConnector="tau">'
            '<ssc:LinearTransformation factor="0.25" offset="0.001"/></ssd:Connection>')


def nested_ssp(tmp_path, exported, inner_in=INNER_IN, extra="", name="nested.ssp"):
    return with_ssd(tmp_path, exported, NESTED.replace("INNER_IN", inner_in).replace("EXTRA", extra), name)


def test_nested_system_is_flattened_with_composed_connections(fmu_paths, exported, tmp_path):
    s = import_ssp(nested_ssp(tmp_path, exported))
    assert [i.name for i in s.instances] == ["MotorGearbox", "arm__RotaryPendulum"]
    assert s.instance("arm__RotaryPendulum").member == "resources/RotaryPendulum.fmu"
    # the system's binding overrides the component's own alpha_0 = 1.0
    assert s.instance("arm__RotaryPendulum").parameters == {"alpha_0": 3.0}
    assert s.instance("MotorGearbox").parameters == {"V": 2.0, "limit_voltage": True}
    # tau -> arm.torque (x 2) -> RotaryPendulum.tau (x 0.25 + 0.001): 0.5 tau + 0.001
    assert {(c.source, c.target, c.factor, c.offset, c.converts) for c in s.connections} == {
        (("MotorGearbox", "tau"), ("arm__RotaryPendulum", "tau"), 0.5, 0.001, True),
        (("arm__RotaryPendulum", "dtheta"), ("MotorGearbox", "omega"), 1.0, 0.0, False)}
    # and it runs as the same system written flat
    flat = from_dict({
        "experiment": {"stop_time": 0.2, "step": 1e-3, "algorithm": "jacobi"},
        "instances": {"MotorGearbox": {"fmu": str(fmu_paths["MotorGearbox"]),
                                       "parameters": {"V": 2.0, "limit_voltage": True}},
                      "RotaryPendulum": {"fmu": str(fmu_paths["RotaryPendulum"]),
                                         "parameters": {"alpha_0": 3.0}}},
        "connections": [{"from": "MotorGearbox.tau", "to": "RotaryPendulum.tau", "factor": 0.5,
                         "offset": 0.001},
                        {"from": "RotaryPendulum.dtheta", "to": "MotorGearbox.omega"}],
        "record": {"variables": ["RotaryPendulum.alpha", "MotorGearbox.tau"]}})
    nested = run(dataclasses.replace(s, record=("arm__RotaryPendulum.alpha", "MotorGearbox.tau"))).data
    expected = run(flat).data
    assert np.array_equal(nested["arm__RotaryPendulum.alpha"], expected["RotaryPendulum.alpha"])
    assert np.array_equal(nested["MotorGearbox.tau"], expected["MotorGearbox.tau"])
    assert np.ptp(expected["MotorGearbox.tau"]) > 1e-3


def test_nested_system_errors_name_the_connection(exported, tmp_path):
    against = ('<ssd:Connection startElement="RotaryPendulum" startConnector="tau" endConnector="torque">'
               '<ssc:LinearTransformation factor="0.25"/></ssd:Connection>')
    _raises(nested_ssp(tmp_path, exported, inner_in=against, name="against.ssp"),
            r"sub-system arm: connection 1 \(RotaryPendulum\.tau -> None\.torque\): its linear "
            r"transformation runs from start to end, but the signal from MotorGearbox\.tau flows "
            "from end to start")
    unknown = INNER_IN.replace('startConnector="torque"', 'startConnector="force"')
    _raises(nested_ssp(tmp_path, exported, inner_in=unknown, name="unknown.ssp"),
            r"sub-system arm has no connector 'force'; its connectors are torque, rate")
    two = '<ssd:Connection startElement="MotorGearbox" startConnector="tau" endElement="arm" endConnector="rate"/>'
    _raises(nested_ssp(tmp_path, exported, extra=two, name="two.ssp"),
            r"connections through sub-system connectors join .*MotorGearbox\.tau.*; expected exactly "
            "one output among them, found 2")
    ghost = '<ssd:Connection startElement="arm" startConnector="rate" endElement="nobody" endConnector="u"/>'
    _raises(nested_ssp(tmp_path, exported, extra=ghost, name="ghost.ssp"),
            "unknown endElement 'nobody'; expected one of the components MotorGearbox or the "
            "sub-systems arm")


def test_flattened_name_used_twice(exported, tmp_path):
    ssd = NESTED.replace("INNER_IN", INNER_IN).replace("EXTRA", "").replace(
        '<ssd:Component name="MotorGearbox"', '<ssd:Component name="arm__RotaryPendulum" '
        'source="resources/RotaryPendulum.fmu"/><ssd:Component name="MotorGearbox"', 1)
    _raises(with_ssd(tmp_path, exported, ssd, "twice.ssp"),
            "component arm__RotaryPendulum: the name is used twice; expected unique names "
            r"\(sub-system names are joined by '__'\)")


# --------------------------------------------------------------- start values in other importers

def _strip_bindings(tmp_path, ssp: Path, name: str) -> Path:
    ssd = re.sub(r"<ssd:ParameterBindings>.*?</ssd:ParameterBindings>", "", read_ssd(ssp), flags=re.S)
    assert "ParameterBinding" not in ssd
    return with_ssd(tmp_path, ssp, ssd, name)


def _off_upright(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    return np.abs(q1 - np.pi / 2) + np.abs(q2)


@pytest.fixture(scope="module")
def closed_loop_ssp(fmu_paths, tmp_path_factory) -> Path:
    """Pendubot + LQR state feedback, released 0.05 rad off upright; the gains and x(0) are
    start values only: with the FMUs' defaults the loop does not hold the Pendubot up."""
    s = dataclasses.replace(pendubot_loop(fmu_paths, algorithm="jacobi", stop_time=2.0),
                            record_interval=None)
    return export_ssp(s, tmp_path_factory.mktemp("loop") / "loop.ssp")


def test_libcosim_applies_the_exported_start_values(closed_loop_ssp, tmp_path):
    record = [("plant", "q1"), ("plant", "q2")]
    rows = run_ssp_in_libcosim(closed_loop_ssp, 1e-3, 2.0, record)
    assert abs(rows[0, 1] - X0[0]) < 1e-3 and abs(rows[0, 2] - X0[1]) < 1e-3  # x(0) was set
    assert _off_upright(rows[0, 1], rows[0, 2]) > 0.09
    assert np.max(_off_upright(rows[1500:, 1], rows[1500:, 2])) < 0.01  # held upright
    ours = run(import_ssp(closed_loop_ssp)).data  # our master on the same archive
    assert np.max(np.abs(ours["plant.q1"][1:] - rows[:, 1])) < 1e-9
    bare = run_ssp_in_libcosim(_strip_bindings(tmp_path, closed_loop_ssp, "bare.ssp"), 1e-3, 2.0, record)
    assert np.max(np.abs(bare[:, 2])) > 1.0  # without the start values the Pendubot falls


def test_ecos_applies_the_start_values_when_the_set_is_named(closed_loop_ssp):
    try:  # not a test dependency; its native library also needs libtbb (Debian: libtbb12)
        import ecospy
    except (ImportError, OSError) as err:
        pytest.skip(f"ecos (ecospy) not usable here: {err}")
    ecospy.EcosLib.set_log_level("warn")

    def ecos_rows(parameter_set):
        rows = []
        with ecospy.EcosSimulation(ssp_path=str(closed_loop_ssp), step_size=1e-3) as sim:
            sim.init(parameter_set=parameter_set)
            for _ in range(2000):
                sim.step()
                rows.append((sim.get_time(), sim.get_real("plant::q1"), sim.get_real("plant::q2")))
            sim.terminate()
        return np.array(rows)

    named = ecos_rows("start-values")
    theirs = run_ssp_in_libcosim(closed_loop_ssp, 1e-3, 2.0, [("plant", "q1"), ("plant", "q2")])
    assert np.max(np.abs(named - theirs)) < 1e-9  # ecos with the set = libcosim
    assert np.max(_off_upright(named[1500:, 1], named[1500:, 2])) < 0.01
    default = ecos_rows(None)  # ecos applies no parameter set unless one is named
    assert np.max(np.abs(default[:, 2])) > 1.0


def test_fmpy_simulate_ssp_ignores_the_parameter_bindings(exported, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp

    bare = _strip_bindings(tmp_path, exported, "bare.ssp")
    with_bindings = simulate_ssp(str(exported), stop_time=0.05, step_size=1e-3)
    without = simulate_ssp(str(bare), stop_time=0.05, step_size=1e-3)
    assert all(np.array_equal(with_bindings[n], without[n]) for n in with_bindings.dtype.names)
    # whereas the bindings change the run for an importer that reads them (ours)
    ours, ours_bare = (run(dataclasses.replace(import_ssp(f), stop_time=0.05)).data for f in (exported, bare))
    assert not np.allclose(ours["RotaryPendulum.dtheta"], ours_bare["RotaryPendulum.dtheta"])
