"""Extraction of FMUs (plain and inside SSP archives): limits, links, failures, stale folders."""
from __future__ import annotations

import errno
import io
import os
import stat
import struct
import subprocess
import zipfile
from pathlib import Path

import pytest

from cosim import safe_zip
from cosim.errors import InputError, RunError
from cosim.fmu_archive import open_fmu, remove_extracted
from cosim.fmu_info import read_fmu
from cosim.private_temp import remove_stale_extractions
from tests.fake_fmus import make_fmu, model_description

XML = model_description("Fake", variables=[("u", "Real", "input", None)])
MB = 1 << 20


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def zeros_fmu(path: Path, size: int) -> Path:
    """A small FMU (deflate) with one entry of ``size`` zero bytes."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", XML)
        z.writestr("binaries/linux64/Fake.so", b"not a library")
        z.writestr("resources/zeros.bin", bytes(size))
    return path


def ssp_holding(path: Path, fmu: Path, extra: dict[str, bytes] | None = None) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        z.write(fmu, "resources/fake.fmu")
        for name, data in (extra or {}).items():
            z.writestr(name, data)
    return path


def _expect(error, call, *words):
    with pytest.raises(error) as info:
        call()
    for word in words:
        assert word in str(info.value), str(info.value)
    return str(info.value)


# ------------------------------------------------------------------------------ private folder

def test_extraction_folder_is_new_private_and_named_after_the_model_and_pid(fmu_paths, temp_dir):
    info, folder = open_fmu(fmu_paths["MotorGearbox"])
    try:
        assert folder.parent == temp_dir
        assert folder.name.startswith(f"uams-MotorGearbox-{os.getpid()}-")
        assert stat.S_IMODE(folder.stat().st_mode) == 0o700
        assert (folder / "modelDescription.xml").read_bytes() == zipfile.ZipFile(
            fmu_paths["MotorGearbox"]).read("modelDescription.xml")
        second = open_fmu(fmu_paths["MotorGearbox"])[1]
        assert second != folder  # never a fixed or shared name
        remove_extracted(second)
    finally:
        remove_extracted(folder)
    assert leftovers(temp_dir) == []


def test_fmu_inside_an_ssp_is_extracted_from_the_archive(fmu_paths, tmp_path, temp_dir):
    ssp = ssp_holding(tmp_path / "system.ssp", fmu_paths["Sine"])
    info, folder = open_fmu(ssp, "resources/fake.fmu")
    try:
        assert info.path == ssp and info.name == "Sine"
        assert (folder / "modelDescription.xml").is_file()
        assert leftovers(temp_dir) == [folder.name]  # the private copy of the entry is gone
    finally:
        remove_extracted(folder)
    assert leftovers(tmp_path) == ["system.ssp", "tmp"]


def test_missing_member_names_the_archive_and_the_entry(fmu_paths, tmp_path, temp_dir):
    ssp = ssp_holding(tmp_path / "system.ssp", fmu_paths["Sine"])
    _expect(InputError, lambda: open_fmu(ssp, "resources/gone.fmu"),
            f"{ssp}: no file entry 'resources/gone.fmu'")
    assert leftovers(temp_dir) == []


# ------------------------------------------------------------------------------------- limits

def test_zip_bomb_declaring_more_than_the_limit_is_refused_before_writing(tmp_path, temp_dir):
    bomb = zeros_fmu(tmp_path / "bomb.fmu", 2 * MB)
    assert bomb.stat().st_size < 64 * 1024  # small on disk, 2 MB expanded
    message = _expect(InputError, lambda: open_fmu(bomb, max_bytes=MB),
                      str(bomb), f"limit of {MB} bytes", "COSIM_MAX_EXTRACT_BYTES")
    assert f"declare {len(XML.encode()) + len(b'not a library') + 2 * MB} bytes" in message
    assert leftovers(temp_dir) == []


def test_limit_from_the_environment_and_a_bad_environment_value(tmp_path, temp_dir, monkeypatch):
    bomb = zeros_fmu(tmp_path / "bomb.fmu", 2 * MB)
    monkeypatch.setenv("COSIM_MAX_EXTRACT_BYTES", str(MB))
    _expect(InputError, lambda: open_fmu(bomb), f"limit of {MB} bytes")
    monkeypatch.setenv("COSIM_MAX_EXTRACT_BYTES", "lots")
    _expect(InputError, lambda: open_fmu(bomb), "COSIM_MAX_EXTRACT_BYTES", "'lots'", "whole number")
    monkeypatch.delenv("COSIM_MAX_EXTRACT_BYTES")
    info, folder = open_fmu(bomb)  # the default (1 GiB) lets 2 MB through
    assert (folder / "resources" / "zeros.bin").stat().st_size == 2 * MB
    remove_extracted(folder)
    assert leftovers(temp_dir) == []


def _lie_about_size(fmu: Path, entry: str, declared: int) -> None:
    """Rewrite the uncompressed size of ``entry`` in the local and central headers."""
    data = bytearray(fmu.read_bytes())
    name = entry.encode()
    for signature, size_at in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        name_at = 30 if signature == b"PK\x03\x04" else 46
        start = 0
        while (start := data.find(signature, start)) >= 0:
            if data[start + name_at:start + name_at + len(name)] == name:
                data[start + size_at:start + size_at + 4] = struct.pack("<I", declared)
            start += 4
    fmu.write_bytes(bytes(data))


def test_entry_expanding_beyond_its_lying_header_does_not_get_past(tmp_path, temp_dir):
    liar = zeros_fmu(tmp_path / "liar.fmu", 4 * MB)
    _lie_about_size(liar, "resources/zeros.bin", 1000)
    with zipfile.ZipFile(liar) as z:  # the directory now claims a harmless size
        assert z.getinfo("resources/zeros.bin").file_size == 1000
    _expect(InputError, lambda: open_fmu(liar, max_bytes=MB), str(liar), "'resources/zeros.bin'")
    assert leftovers(temp_dir) == []


def test_write_budget_stops_an_entry_at_the_limit():
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("big.bin", bytes(3 * MB))
    out = io.BytesIO()
    limits = safe_zip.ExtractLimits(max_bytes=MB, max_entries=10)
    with zipfile.ZipFile(buffer) as z:
        _expect(InputError, lambda: safe_zip.copy_entry(
            "archive.fmu", z, z.getinfo("big.bin"), out, safe_zip.ByteBudget("archive.fmu", limits)),
            "archive.fmu: zip entry 'big.bin' expands past the limit of 1048576 bytes")
    assert len(out.getvalue()) <= MB


def test_entry_count_limit(tmp_path, temp_dir):
    many = make_fmu(tmp_path / "many.fmu", XML, {f"resources/f{k}.txt": b"x" for k in range(20)})
    _expect(InputError, lambda: open_fmu(many, max_entries=10), str(many), "22 entries",
            "limit of 10", "COSIM_MAX_EXTRACT_ENTRIES")
    assert leftovers(temp_dir) == []


def test_limits_apply_to_the_ssp_and_to_the_fmu_inside_it(tmp_path, temp_dir):
    bomb = zeros_fmu(tmp_path / "bomb.fmu", 2 * MB)
    ssp = ssp_holding(tmp_path / "inner.ssp", bomb)  # the FMU is small, its content is not
    _expect(InputError, lambda: open_fmu(ssp, "resources/fake.fmu", max_bytes=MB),
            f"{ssp}: resources/fake.fmu: the archive's entries declare", f"limit of {MB}")
    outer = ssp_holding(tmp_path / "outer.ssp", make_fmu(tmp_path / "ok.fmu", XML),
                        {"resources/zeros.bin": bytes(2 * MB)})
    _expect(InputError, lambda: open_fmu(outer, "resources/fake.fmu", max_bytes=MB),
            f"{outer}: the archive's entries declare", f"limit of {MB}")
    assert leftovers(temp_dir) == []


# --------------------------------------------------------------------------- links and names

def _with_symlink(path: Path, link: str, target: str, then: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", XML)
        z.writestr("binaries/linux64/Fake.so", b"not a library")
        info = zipfile.ZipInfo(link)
        info.external_attr = (stat.S_IFLNK | 0o777) << 16
        z.writestr(info, target)
        for name, data in then.items():
            z.writestr(name, data)
    return path


def test_symlink_entry_is_refused_and_nothing_is_written_through_it(tmp_path, temp_dir):
    outside = tmp_path / "outside"
    outside.mkdir()
    evil = _with_symlink(tmp_path / "link.fmu", "resources/out", str(outside),
                         {"resources/out/planted.txt": b"payload"})
    _expect(InputError, lambda: open_fmu(evil), str(evil), "'resources/out' is a symbolic link")
    _expect(InputError, lambda: read_fmu(evil), "is a symbolic link")
    assert list(outside.iterdir()) == [] and leftovers(temp_dir) == []


@pytest.mark.parametrize("entries, words", [
    ({"../escaped.txt": b"x"}, "would escape the extraction folder"),
    ({"/abs.txt": b"x"}, "would escape the extraction folder"),
    ({"resources/a": b"x", "resources/a/b": b"y"}, "'resources/a' is both a file and a folder"),
])
def test_bad_entry_names(tmp_path, temp_dir, entries, words):
    bad = make_fmu(tmp_path / "bad.fmu", XML, entries)
    _expect(InputError, lambda: open_fmu(bad), str(bad), words)
    assert leftovers(temp_dir) == [] and not (tmp_path / "escaped.txt").exists()


# ---------------------------------------------------------------------------------- failures

def test_disk_full_during_extraction_removes_the_partial_folder(fmu_paths, temp_dir, monkeypatch):
    real_copy = safe_zip.copy_entry

    class FullDisk:
        def __init__(self, out):
            self.out = out

        def write(self, data):
            self.out.write(data[:10])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(safe_zip, "copy_entry",
                        lambda label, z, info, out, budget: real_copy(label, z, info, FullDisk(out), budget))
    message = _expect(RunError, lambda: open_fmu(fmu_paths["Sine"]), str(fmu_paths["Sine"]),
                      "No space left on device")
    assert "extracting" in message
    assert leftovers(temp_dir) == []


def test_disk_full_while_copying_an_ssp_member_leaves_nothing(fmu_paths, tmp_path, temp_dir, monkeypatch):
    ssp = ssp_holding(tmp_path / "system.ssp", fmu_paths["Sine"])
    real_copy = safe_zip.copy_entry

    class FullDisk:
        def write(self, data):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(safe_zip, "copy_entry",
                        lambda label, z, info, out, budget: real_copy(label, z, info, FullDisk(), budget))
    _expect(RunError, lambda: open_fmu(ssp, "resources/fake.fmu"),
            f"{ssp}: resources/fake.fmu", "No space left on device")
    assert leftovers(temp_dir) == []


def test_corrupt_entry_is_an_input_error_and_leaves_no_folder(tmp_path, temp_dir):
    fmu = zeros_fmu(tmp_path / "corrupt.fmu", 100_000)
    data = bytearray(fmu.read_bytes())
    at = data.find(b"resources/zeros.bin") + len("resources/zeros.bin") + 20
    data[at:at + 8] = b"\xff" * 8  # damage the deflate stream of the first local entry
    fmu.write_bytes(bytes(data))
    _expect(InputError, lambda: open_fmu(fmu), str(fmu), "'resources/zeros.bin' cannot be read")
    assert leftovers(temp_dir) == []


# ------------------------------------------------------------------------------ stale folders

def _dead_pid() -> int:
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


def test_stale_folders_of_dead_processes_go_and_the_others_stay(temp_dir, tmp_path):
    dead = _dead_pid()
    alive = subprocess.Popen(["sleep", "60"])
    try:
        stale = temp_dir / f"uams-Pendubot-{dead}-abcd1234"
        (stale / "binaries").mkdir(parents=True)
        stale_copy = temp_dir / f"uams-plant-{dead}-abcd1234.fmu"
        stale_copy.write_bytes(b"zip")
        kept = [temp_dir / f"uams-Pendubot-{alive.pid}-abcd1234",  # a live process's
                temp_dir / f"uams-Pendubot-{os.getpid()}-abcd1234",  # ours
                temp_dir / f"other-{dead}-abcd1234"]  # not ours by name
        for folder in kept:
            folder.mkdir()
        link = temp_dir / f"uams-Link-{dead}-abcd1234"  # a link is never followed or removed
        target = tmp_path / "target"
        target.mkdir()
        (target / "keep.txt").write_text("keep")
        link.symlink_to(target)
        removed = remove_stale_extractions(temp_dir)
        assert sorted(removed) == sorted([stale, stale_copy])
        assert all(p.exists() for p in kept) and link.is_symlink()
        assert (target / "keep.txt").read_text() == "keep"
    finally:
        alive.kill()
        alive.wait()


@pytest.mark.skipif(os.getuid() != 0, reason="making a folder of another user needs root")
def test_stale_folder_of_another_user_stays(temp_dir):
    foreign = temp_dir / f"uams-Pendubot-{_dead_pid()}-abcd1234"
    foreign.mkdir()
    os.chown(foreign, 65534, 65534)
    assert remove_stale_extractions(temp_dir) == [] and foreign.is_dir()


def test_open_fmu_removes_stale_folders_first(fmu_paths, temp_dir):
    stale = temp_dir / f"uams-Sine-{_dead_pid()}-abcd1234"
    stale.mkdir()
    _, folder = open_fmu(fmu_paths["Sine"])
    remove_extracted(folder)
    assert leftovers(temp_dir) == []
