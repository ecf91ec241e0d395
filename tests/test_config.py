"""The take file: defaults are the paper's, every bad file is rejected before work, docs can't drift."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from wasou_ik.cli import main
from wasou_ik.config import load_config, parse_config, render_docs
from wasou_ik.errors import InputError

REPO = Path(__file__).resolve().parents[1]


def _write(tmp_path: Path, text: str, name: str = "take.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


@pytest.fixture()
def takes(tmp_path: Path) -> Path:
    """A take file pointing at two existing (empty) take files next to it."""
    (tmp_path / "a.bvh").write_text("x")
    (tmp_path / "b.bvh").write_text("x")
    return _write(tmp_path, """
        [suit]
        path = "a.bvh"
        [kimono]
        path = "b.bvh"
    """)


def test_docs_file_matches_the_dataclasses():
    doc = (REPO / "docs" / "take_file.md").read_text(encoding="utf-8")
    assert doc == render_docs(), "docs/take_file.md is stale: run `python -m wasou_ik.config > docs/take_file.md`"


def test_every_setting_is_documented():
    doc = render_docs()
    for key in ("d_mm", "posture_weight", "mode", "w_d", "w_f", "w_v", "w_chi", "w_c1", "w_c2", "w_o", "k",
                "frames", "name_map", "urdf", "video_fps", "offset_frames", "images", "hide", "output"):
        assert f"| `{key}` |" in doc, key


def test_defaults_are_the_papers_values(takes: Path):
    cfg = load_config(takes)
    assert cfg.ik.d_mm == 5.0  # §8.3
    assert cfg.ik.mode == "frame"
    assert cfg.timing.fps == 59.94  # §8.1: joint data brought to the video rate
    from wasou_ik.pipeline import _match_params

    m, _ = _match_params(cfg)  # the take file holds overrides of a preset: here none
    assert (m.w_d, m.w_f, m.w_v, m.w_chi, m.w_c1, m.w_c2, m.w_o) == (1, 15, 3, 500, 600, 200, 300)  # §8.2.1
    assert (m.k, m.iterations, cfg.matching.solver) == (64, 10, "trws")  # k: the default preset's
    assert cfg.rig.name == "paper25"
    assert cfg.actor.urdf == "measure"
    assert cfg.kimono.hide == "occluded"


def test_relative_paths_resolve_against_the_take_file(takes: Path, tmp_path: Path, monkeypatch):
    monkeypatch.chdir("/")
    cfg = load_config(takes)
    assert cfg.resolve(cfg.suit.path) == tmp_path / "a.bvh"
    assert cfg.output_dir == tmp_path / "take_out"
    assert cfg.title == "take"


@pytest.mark.parametrize("body, key, reason", [
    ('[suit]\npath="a.bvh"\nframs=[0,10]\n[kimono]\npath="b.bvh"', "suit.frams", "unknown key"),
    ('colour="red"\n[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"', "colour", "unknown key"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[ik]\nd_mm="5"', "ik.d_mm", "must be a number"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[ik]\nd_mm=0', "ik.d_mm", "must be > 0"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[ik]\nmode="fast"', "ik.mode", "must be one of"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[matching]\nk=0', "matching.k", "must be ≥ 1"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[matching]\nk=2.5', "matching.k", "must be an integer"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[matching]\nw_c1=-1', "matching.w_c1", "must be ≥ 0"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[outputs]\nnpz="yes"', "outputs.npz", "true or false"),
    ('[suit]\npath="a.bvh"\nframes=[10,5]\n[kimono]\npath="b.bvh"', "suit.frames", "start < stop"),
    ('[suit]\npath="missing.bvh"\n[kimono]\npath="b.bvh"', "suit.path", "file not found"),
    ('[suit]\npath="a.bvh"', "kimono.path", "missing"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[actor]\nurdf="nope.urdf"', "actor.urdf", "file not found"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[rig]\nname="paper99"', "rig.name", "unknown rig"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[[camera]]\nvideo_fps=59.94', "camera[0].file", "exactly one"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[[camera]]\nfile="cam.json"', "camera[0].file", "file not found"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[[camera]]\nsynthetic=true\nimages="frames"',
     "camera[0].images", "folder not found"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\n[matching]\nanchors=[{joint="head", suit_frame=3}]',
     "matching.anchors[0].kimono_frame", "missing"),
    ('[synthetic]\nseed=1\n[suit]\npath="a.bvh"', "suit", "not allowed together"),
    ('hide="none"\n[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"', "hide", "unknown key"),
    ('[suit]\npath="a.bvh"\n[kimono]\npath="b.bvh"\nhide="all"', "kimono.hide", "must be one of"),
    ('[suit\npath="a.bvh"', "toml", ""),
])
def test_bad_take_files_name_the_key_and_the_reason(tmp_path: Path, body: str, key: str, reason: str):
    (tmp_path / "a.bvh").write_text("x")
    (tmp_path / "b.bvh").write_text("x")
    p = _write(tmp_path, body)
    with pytest.raises(InputError) as err:
        load_config(p)
    assert err.value.source == str(p)
    assert err.value.field == key
    assert reason in err.value.problem


def test_run_rejects_a_bad_take_file_before_any_work(tmp_path: Path, capsys):
    (tmp_path / "a.bvh").write_text("x")
    p = _write(tmp_path, '[suit]\npath="a.bvh"\n[kimono]\npath="gone.bvh"\noutput_dir="x"\n')
    assert main(["run", str(p)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(p) in err[0] and "kimono.output_dir" in err[0] and "unknown key" in err[0]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.bvh", "take.toml"]  # nothing written


def test_in_memory_config_validates_too():
    cfg = parse_config({"synthetic": {"seed": 3}, "camera": [{"synthetic": True}]}, source="demo")
    assert cfg.synthetic.seed == 3 and cfg.camera_name(0) == "cam0"
    with pytest.raises(InputError, match="synthetic.seconds: must be > 0"):
        parse_config({"synthetic": {"seconds": 0}}, source="demo")


def test_take_files_and_the_cli_match_with_the_same_k():
    """k is the preset's (default 64) in every example take file, the demo, and `wasou-ik match`."""
    from pathlib import Path

    from matching import MatchParams
    from wasou_ik.cli.demo import demo_config
    from wasou_ik.pipeline import _match_params

    assert MatchParams.default().k == 64 and MatchParams.paper().k == 200
    examples = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))
    assert examples
    for cfg in [load_config(p, check_files=False) for p in examples] + [demo_config("unused")]:
        params, _anchors = _match_params(cfg)
        assert params == MatchParams.default(), cfg.source
    paper = parse_config({"synthetic": {}, "matching": {"preset": "paper", "w_f": 20.0}}, check_files=False)
    params, _ = _match_params(paper)
    assert params.k == 200 and params.w_f == 20.0 and params == MatchParams.paper().with_(w_f=20.0)


def test_matching_keys_are_the_match_params_fields(tmp_path):
    """[matching] is generated from MatchParams: every field is a key, of the field's type, unset
    = the preset's value; an unknown key is one line naming the take file and the key."""
    import dataclasses
    import typing

    from matching import MatchParams
    from wasou_ik.config import MATCH_LIMITS, MatchingSection
    from wasou_ik.pipeline import _match_params

    params = {f.name for f in dataclasses.fields(MatchParams)}
    keys = [f.name for f in dataclasses.fields(MatchingSection)]
    assert set(keys) == params | {"preset", "solver", "anchors"} and set(MATCH_LIMITS) <= params
    hints, ours = typing.get_type_hints(MatchParams), typing.get_type_hints(MatchingSection)
    assert all(ours[k] == (hints[k] | None) for k in params)
    assert all(getattr(MatchingSection(), k) is None for k in params)
    cfg = parse_config({"synthetic": {}, "matching": {"first_pass_k": 30, "time_map": "none", "realign_mm": 4.5}},
                       check_files=False)
    got, _ = _match_params(cfg)  # fields the old hand-written list did not have
    assert got == MatchParams.default().with_(first_pass_k=30, time_map="none", realign_mm=4.5)
    f = tmp_path / "t.toml"
    f.write_text("[synthetic]\n[matching]\nfirst_pass_kk = 3\n")
    with pytest.raises(InputError) as exc:
        load_config(f)
    msg = str(exc.value)
    assert msg.startswith(f"{f}: matching.first_pass_kk: unknown key; [matching] has: preset, solver, w_d,")
    assert "\n" not in msg
    f.write_text('[synthetic]\n[matching]\ntime_map = "warp"\n')
    with pytest.raises(InputError, match=r"t\.toml: matching\.time_map: must be one of 'none', 'dp'"):
        load_config(f)
    f.write_text('[synthetic]\n[matching]\nfirst_pass_k = 2.5\n')
    with pytest.raises(InputError, match=r"t\.toml: matching\.first_pass_k: must be an integer"):
        load_config(f)


def test_every_toml_file_is_read_by_one_rule(tmp_path):
    """Take files and rig / map / joint-set tables share one reader: missing, not UTF-8 and not TOML
    each give one line naming the file and the field."""
    from wasou_ik.data_files import read_toml_file
    from wasou_ik.errors import InputError
    from wasou_ik.rig import load_rig

    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe[ik]\n")
    broken = tmp_path / "broken.toml"
    broken.write_text("[ik\n", encoding="utf-8")
    for loader, field in ((load_config, "toml"), (load_rig, "toml"), (lambda p: read_toml_file(p, "x"), "toml")):
        for p in (bad, broken):
            with pytest.raises(InputError) as e:
                loader(p)
            assert str(e.value).startswith(f"{p}: {field}: "), str(e.value)
    with pytest.raises(InputError, match=r"missing\.toml: take file: file not found"):
        load_config(tmp_path / "missing.toml")
    ok = tmp_path / "ok.toml"
    ok.write_text("a = 1\n", encoding="utf-8")
    assert read_toml_file(ok, "x") == {"a": 1}
