"""User text (a scenario's name, paths) is printed as text: no rich markup, and
control characters shown escaped (issue 12, item 11)."""

import json
import subprocess
import sys


def _bumperlab(*args):
    return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


# markup that closes a tag never opened, an ANSI colour, an OSC title and a bell
NAME = r"[/bold] closing [red]x\e[31mred\e]0;pwned\a"
SHOWN = "[/bold] closing [red]x\\x1b[31mred\\x1b]0;pwned\\x07"


def test_a_name_with_markup_and_escape_codes_is_printed_as_text(tmp_path):
    sc = tmp_path / "s.yaml"
    sc.write_text(f'version: 1\nname: "{NAME}"\nsensors: [{{kind: lidar2d, subrays: 1}}]\n'
                  "ground_truth: exact\n")
    out = tmp_path / "[bold]out[/bold]"
    r = _bumperlab("run", sc, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "\x1b" not in r.stderr + r.stdout
    assert "\x07" not in r.stderr + r.stdout
    assert f"{SHOWN}: TPR / FPR per item" in r.stderr
    res = json.loads((out / "results.json").read_text())
    decision = res["bumper"]["decision"].upper()
    assert r.stderr.splitlines()[-1] == f"{sc}: bumper {decision}; results in {out}/results.json"
    assert res["scenario"]["name"] == "[/bold] closing [red]x\x1b[31mred\x1b]0;pwned\x07"


def test_paths_with_control_characters_are_escaped_in_messages(tmp_path):
    sc = tmp_path / "bad\x1b[2J\nname.yaml"
    sc.write_text("version: 1\nname: [unclosed\n")
    r = _bumperlab("validate", sc)
    assert r.returncode == 2
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and "\x1b" not in r.stderr, r.stderr
    assert lines[0].startswith(f"bumperlab: error: {tmp_path}/bad\\x1b[2J\\nname.yaml: broken YAML")
    out = tmp_path / "[/bold]o\rut"
    r = _bumperlab("render", tmp_path / "missing.yaml", "--out", out)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert "\r" not in r.stderr and "missing.yaml: cannot read the file" in r.stderr
