import subprocess
import sys

from facer.cli import build_parser, main

COMMANDS = {"batch", "export", "gallery", "info", "plane", "play", "preset", "render", "studio"}


def test_every_command_is_registered_with_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert COMMANDS <= set(sub.choices)
    for name in COMMANDS:
        text = sub.choices[name].format_help()
        assert text.startswith(f"usage: facer {name}") and len(text) > 200


def test_no_command_prints_help_and_fails(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_console_entry_point_runs_as_module():
    out = subprocess.run([sys.executable, "-m", "facer", "--version"], capture_output=True,
                         text=True, check=True)
    assert out.stdout.startswith("facer ")


def test_facer_errors_become_one_line_and_exit_2(tmp_path, capsys):
    missing = tmp_path / "nope.toml"
    assert main(["play", str(missing), "-o", str(tmp_path / "x.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("facer play: error:") and "nope.toml" in err[-1]
    assert len(err) == 1, "the missing clip is reported before the face is built"
    assert not (tmp_path / "x.mp4").exists()
