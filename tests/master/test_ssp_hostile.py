"""SSP archives as other tools (or damage) make them: every fault is one line naming the
archive, the member or element and what is wrong, exit 2 from `pcosim run`; parameter values
given in another unit are converted to the FMU variable's unit, or refused."""
import re
import struct
import subprocess
import sys
import zipfile

import pytest

from orchestrator.build import resolve_fmus
from orchestrator.scenario import ScenarioError, load_scenario
from orchestrator.shipped import SCENARIO_DIR
from orchestrator.ssp import ANNOTATION, export_ssp, load_ssp

PANTOGRAPH_SSV = "resources/pantograph.ssv"


@pytest.fixture(scope="module")
def good(tmp_path_factory, fmu_dir):
    sc = load_scenario(SCENARIO_DIR / "asm2_single.toml").with_run(stop_time=0.5)
    return export_ssp(sc, tmp_path_factory.mktemp("ssp") / "good.ssp", paths=resolve_fmus(sc, fmu_dir))


def _members(good) -> dict:
    with zipfile.ZipFile(good) as z:
        return {n: z.read(n) for n in z.namelist()}


def _write(path, files: dict, method=zipfile.ZIP_STORED):
    with zipfile.ZipFile(path, "w", method) as z:
        for n, data in files.items():
            z.writestr(n, data)
    return path


def _ssd(good, tmp_path, name, edit):
    files = _members(good)
    files["SystemStructure.ssd"] = edit(files["SystemStructure.ssd"].decode()).encode()
    return _write(tmp_path / name, files)


def _central(data: bytearray, member: str) -> int:
    """The offset of ``member``'s central directory entry (its name follows 46 bytes of it)."""
    return data.rfind(member.encode()) - 46


def _patched(good, tmp_path, name, member, offset, value):
    """The archive with a 2-byte field of ``member``'s central directory entry set."""
    data = bytearray((_write(tmp_path / name, _members(good))).read_bytes())
    struct.pack_into("<H", data, _central(data, member) + offset, value)
    (tmp_path / name).write_bytes(data)
    return tmp_path / name


def _damaged(good, tmp_path):
    p = _write(tmp_path / "damaged.ssp", _members(good), zipfile.ZIP_DEFLATED)
    with zipfile.ZipFile(p) as z:
        info = z.getinfo("SystemStructure.ssd")
    data = bytearray(p.read_bytes())
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    for k in range(start + 20, start + 60):
        data[k] ^= 0x5A
    p.write_bytes(data)
    return p


def _ssv(good, tmp_path, name, text):
    files = _members(good)
    files[PANTOGRAPH_SSV] = text.encode() if isinstance(text, str) else text
    return _write(tmp_path / name, files)


def _cases(good, tmp_path):
    ssv = _members(good)[PANTOGRAPH_SSV].decode()
    no_annotation = lambda s: re.sub(r"\s*<ssd:Annotations>.*</ssd:Annotations>", "", s, flags=re.S)  # noqa: E731
    return [
        (_ssd(good, tmp_path, "nameless.ssp", lambda s: s.replace('<ssd:Component name="catenary" ', '<ssd:Component ')),
         "component 1 (source 'resources/catenary_CatenaryASM2.fmu') has no name"),
        (_ssd(good, tmp_path, "twice.ssp", lambda s: s.replace('Component name="pantograph"', 'Component name="catenary"')),
         "two components are named 'catenary'; each needs a name of its own"),
        (_ssd(good, tmp_path, "factor.ssp", lambda s: s.replace(
            'endConnector="F_contact_1"/>', 'endConnector="F_contact_1"><ssc:LinearTransformation factor="abc"/>'
            '</ssd:Connection>')),
         "the linear transformation of the connection pantograph.F_contact -> catenary.F_contact_1 has "
         "factor='abc', which is not a number"),
        (_ssd(good, tmp_path, "stop.ssp", lambda s: no_annotation(s).replace(
            "</ssd:System>", '</ssd:System><ssd:DefaultExperiment startTime="0" stopTime="abc"/>')),
         "its DefaultExperiment has stopTime='abc', which is not a number"),
        (_ssd(good, tmp_path, "truncated_ssd.ssp", lambda s: s[: len(s) // 2]),
         "member 'SystemStructure.ssd' is not valid XML: "),
        (_ssv(good, tmp_path, "truncated_ssv.ssp", ssv[: len(ssv) // 2]),
         f"member '{PANTOGRAPH_SSV}' is not valid XML"),
        (_ssv(good, tmp_path, "bad_value.ssp", ssv.replace('value="157.3"', 'value="heavy"')),
         "component 'pantograph', parameter 'F_static': could not convert string to float: 'heavy'"),
        (_damaged(good, tmp_path), "member 'SystemStructure.ssd' is damaged"),
        (_patched(good, tmp_path, "encrypted.ssp", "SystemStructure.ssd", 8, 1),
         "member 'SystemStructure.ssd' is encrypted; pcosim reads unencrypted archives only"),
        (_patched(good, tmp_path, "deflate64.ssp", "resources/catenary_CatenaryASM2.fmu", 10, 9),
         "member 'resources/catenary_CatenaryASM2.fmu' is compressed by method 9 (e.g. 9 is deflate64)"),
        (_ssv(good, tmp_path, "kg.ssp", ssv.replace('unit="N"', 'unit="kg"')),
         "component 'pantograph', parameter 'F_static' (in resources/pantograph.ssv): unit 'kg' (mass) does not "
         "convert to 'N' (force)"),
    ]


def test_faulty_archives_get_one_line_naming_what_is_wrong_and_exit_2(good, tmp_path):
    for path, message in _cases(good, tmp_path):
        with pytest.raises(ScenarioError) as exc:
            load_ssp(path, tmp_path / "u")
        assert f"SSP archive '{path.name}'" in str(exc.value) and message in str(exc.value), (path.name, exc.value)
        done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(path), "--out",
                               str(tmp_path / "o"), "--no-progress"], capture_output=True, text=True, timeout=300)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and message in done.stderr, done.stderr


def test_an_fmu_larger_than_the_free_space_is_refused_before_unpacking(good, tmp_path, monkeypatch):
    """An FMU larger than the free space of the folder it would be unpacked into (reported as
    0.5 MiB here, as a 2 GiB member meets a small temporary folder): refused by name before a
    byte is written (an OSError mid-way would leave half an FMU)."""
    import shutil
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage(2 ** 30, 2 ** 30 - 2 ** 19, 2 ** 19))
    with pytest.raises(ScenarioError, match=r"the FMU 'resources/catenary_CatenaryASM2\.fmu' of component 'catenary' "
                                            r"is 1\.0 MiB unpacked, more than the 0\.5 MiB free"):
        load_ssp(good, tmp_path / "u")
    assert not list((tmp_path / "u").rglob("*.fmu"))


def test_parameter_values_in_another_unit_are_converted(good, tmp_path):
    """F_static = 0.1573 kN is 157.3 N (by the unit's name); a unit the set defines by its
    base units (here 'daN', 10 N) is converted by that definition."""
    ssv = _members(good)[PANTOGRAPH_SSV].decode()
    kn = load_ssp(_ssv(good, tmp_path, "kn.ssp", ssv.replace('value="157.3" unit="N"', 'value="0.1573" unit="kN"')),
                  tmp_path / "u1")
    assert kn.instance("pantograph").parameters["F_static"] == pytest.approx(157.3, rel=1e-15)
    dan = ssv.replace('value="157.3" unit="N"', 'value="15.73" unit="daN"').replace(
        "</ssv:Parameters>", '</ssv:Parameters><ssv:Units><ssc:Unit xmlns:ssc="http://ssp-standard.org/SSP1/'
        'SystemStructureCommon" name="daN"><ssc:BaseUnit kg="1" m="1" s="-2" factor="10"/></ssc:Unit></ssv:Units>')
    back = load_ssp(_ssv(good, tmp_path, "dan.ssp", dan), tmp_path / "u2")
    assert back.instance("pantograph").parameters["F_static"] == pytest.approx(157.3, rel=1e-15)
    same = load_ssp(good, tmp_path / "u3")
    assert same.instance("pantograph").parameters["F_static"] == 157.3 and not same.notes


def test_an_archive_without_our_annotation_says_so(good, tmp_path):
    p = _ssd(good, tmp_path, "foreign.ssp",
             lambda s: re.sub(r"\s*<ssd:Annotations>.*</ssd:Annotations>", "", s, flags=re.S))
    sc = load_ssp(p, tmp_path / "u")
    assert len(sc.notes) == 1 and ANNOTATION in sc.notes[0] and "evaluation window" in sc.notes[0]
    assert sc.notes[0] in sc.warnings(resolve_fmus(sc, None))
