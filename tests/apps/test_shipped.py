"""Shipped scenarios, studies and designs by name (a file that exists wins), ``pcosim list``,
and the cache of built FMUs (``PCOSIM_CACHE``, ``pcosim cache``, a cache that cannot be
written)."""
import zipfile

import pytest

from catenary_model.fe import load_design
from catenary_model.fe.design import DESIGN_DIR, PRESETS
from orchestrator.apps.cli import main
from orchestrator.cache import cache_folder, cache_root
from orchestrator.scenario import ScenarioError, load_scenario
from orchestrator.shipped import SCENARIO_DIR, STUDY_DIR, resolve, shipped_names, shipped_titles
from orchestrator.study import StudyError, load_study
from pcosim_base import InputError


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_shipped_files_are_found_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert shipped_names("scenario") == sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    assert len(shipped_names("scenario")) == 7 and len(shipped_names("study")) == 3
    assert load_scenario("asm2_single").title == shipped_titles("scenario")["asm2_single"]
    study = load_study("asm2_speed_sweep")  # its base is the shipped asm2_single, by name
    assert study.base_path == SCENARIO_DIR / "asm2_single.toml"
    assert len(study.cases()) == 7


def test_a_file_that_exists_wins_over_a_shipped_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "asm2_single").write_text((SCENARIO_DIR / "asm2_double.toml").read_text())
    assert resolve("asm2_single", "scenario").resolve() == tmp_path / "asm2_single"
    assert load_scenario("asm2_single").title == shipped_titles("scenario")["asm2_double"]
    (tmp_path / "asm2_double").mkdir()  # a folder (a run's output, say) does not count
    assert resolve("asm2_double", "scenario") == SCENARIO_DIR / "asm2_double.toml"
    # a study's base: a file beside the study wins, else the shipped scenario
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "study.toml").write_text((STUDY_DIR / "asm2_speed_sweep.toml").read_text())
    assert load_study(tmp_path / "s" / "study.toml").base_path == SCENARIO_DIR / "asm2_single.toml"
    mine = (SCENARIO_DIR / "asm2_single.toml").read_text().replace('title = "', 'title = "mine: ')
    (tmp_path / "s" / "asm2_single").write_text(mine)
    study = load_study(tmp_path / "s" / "study.toml")
    assert study.base_path == tmp_path / "s" / "asm2_single" and study.base.title.startswith("mine: ")
    # a design: a file named like a preset wins over it
    text = (DESIGN_DIR / "seed.toml").read_text().replace("spans = 30", "spans = 4")
    (tmp_path / "seed").write_text(text)
    assert load_design("seed").spans == 4
    assert load_design("en50318_2002").name == "en50318_2002"


def test_an_unknown_name_is_one_line_listing_the_shipped_names(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError, match="unknown shipped scenario 'asm2_singel'; the shipped scenarios are "
                                            "asm2_double, asm2_multiple, asm2_single,"):
        load_scenario("asm2_singel")
    with pytest.raises(StudyError, match="unknown shipped study 'sweep'; the shipped studies are asm2_separation_sweep"):
        load_study("sweep")
    for argv, what in ((("run", "asm2", "--out", "x"), "scenario"), (("study", "nosuch", "--out", "x"), "study"),
                       (("export", "nosuch", "--out", "x.ssp"), "scenario")):
        code, _, err = run(capsys, *argv)
        assert code == 2 and err.count("\n") == 1 and f"unknown shipped {what}" in err, err
    code, _, err = run(capsys, "fe", "static", "--design", "nosuch", "--out", "x")
    assert code == 2 and err.count("\n") == 1 and "seed" in err and "en50318_2002" in err
    assert list(tmp_path.iterdir()) == []  # nothing written
    # a path that is not there keeps the reader's message
    code, _, err = run(capsys, "run", "mine.toml", "--out", "x")
    assert code == 2 and "scenario file 'mine.toml' does not exist" in err


def test_pcosim_list_names_every_shipped_file_with_its_description(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    for kind in ("scenario", "study"):
        for name, title in shipped_titles(kind).items():
            assert f"  {name}" in out and title in out
    for name in PRESETS:
        assert f"  {name} " in out
    assert all(len(line) <= 130 for line in out.splitlines())


def test_the_cache_is_where_pcosim_cache_says_and_clears(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PCOSIM_CACHE", str(tmp_path / "c"))
    assert cache_root() == tmp_path / "c"
    folder = cache_folder("fmus", "0123456789abcdef0123")
    assert folder == tmp_path / "c" / "fmus" / "0123456789abcdef"
    with zipfile.ZipFile(folder / "X.fmu", "w") as z:
        z.writestr("modelDescription.xml", "<x/>")
    (tmp_path / "c" / "mine.txt").write_text("not pcosim's")
    code, out, _ = run(capsys, "cache")
    assert code == 0 and str(tmp_path / "c") in out and "1 FMU(s)" in out and "fmus/0123456789abcdef/X.fmu" in out
    code, out, _ = run(capsys, "cache", "--clear")
    assert code == 0 and "removed 1 FMU(s)" in out
    assert not (tmp_path / "c" / "fmus").exists() and (tmp_path / "c" / "mine.txt").exists()
    monkeypatch.delenv("PCOSIM_CACHE")
    assert cache_root().name == "pcosim"  # the platform's cache folder


def test_a_cache_that_cannot_be_written_is_one_line_naming_it(tmp_path, monkeypatch, capsys):
    (tmp_path / "afile").write_text("")
    bad = tmp_path / "afile" / "cache"
    monkeypatch.setenv("PCOSIM_CACHE", str(bad))
    with pytest.raises(InputError, match=f"the cache folder '{bad}' cannot be written .*; set PCOSIM_CACHE"):
        cache_folder("fmus", "0" * 64)
    for argv in (("build",), ("build", "--native", "--fmu", "Pantograph2Mass"),
                 ("run", "asm2_single", "--out", str(tmp_path / "out"))):
        code, _, err = run(capsys, *argv)
        assert code == 2 and err.count("\n") == 1 and str(bad) in err and "PCOSIM_CACHE" in err, (argv, err)
    assert not (tmp_path / "out").exists()
