"""README.md's shell commands name things that exist: every command a console script of the
environment (``.venv/bin/NAME``, or a bare NAME only after the README has said to activate it),
every ``stickslip`` subcommand and ``make`` target defined, every scene, config and profile path
a file of the repository or a packaged scene. Read from the text, nothing long is run."""
import re
import shlex
import sys
from pathlib import Path

import pytest

from stickslip_core.cli import SUBCOMMANDS
from stickslip_core.cli.bench import SCRIPTS
from stickslip_core.errors import InputError
from stickslip_core.scene import example_scene_path, load_scene, packaged_scenes

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent          # the environment's scripts: .venv/bin on a `make test` run
ACTIVATE = "source .venv/bin/activate"
SHELL_WORDS = {"for", "do", "done", "in"}
PATH_OPTIONS = {"--configfile", "--profile", "--scene"}


def shell_blocks(text):
    """(offset, command line) of every shell line in Markdown: indented code blocks and ```sh
    fences, with backslash continuations joined."""
    out = []
    for m in re.finditer(r"```sh\n(.*?)```", text, re.S):
        out += [(m.start(), line) for line in _joined(m.group(1).splitlines())]
    prose = re.sub(r"```.*?```", lambda m: " " * len(m.group(0)), text, flags=re.S)
    for m in re.finditer(r"(?:(?<=\n\n)(?: {4}.*\n)+)", prose):
        out += [(m.start(), line) for line in _joined(line[4:] for line in m.group(0).splitlines())]
    return sorted(out)


def _joined(lines):
    buf = ""
    for line in lines:
        if line.rstrip().endswith("\\"):
            buf += line.rstrip()[:-1] + " "
            continue
        if (buf + line).strip():
            yield buf + line
        buf = ""


def simple_commands(line):
    """The simple commands of a shell line (split at ; && || | and the words of ``for``), each a
    list of words, redirections removed."""
    lex = shlex.shlex(line, posix=True, punctuation_chars=";&|<>()")
    lex.whitespace_split = True
    lex.commenters = "#"
    words, cmds, skip = [], [], False
    for tok in lex:
        if skip:
            skip = False
        elif tok in (">", ">>", "<", "2>"):
            skip = True
        elif set(tok) <= set(";&|()"):
            cmds.append(words)
            words = []
        elif not words and tok in SHELL_WORDS:
            continue
        else:
            words.append(tok)
    cmds.append(words)
    return [c for c in cmds if c and not (c[0] == "for" or (len(c) > 1 and c[1] == "in"))]


def problems(words, offset, activated_at):
    """What a simple command names that does not exist (an empty list when all of it does)."""
    cmd, args = words[0], words[1:]
    if cmd.startswith("for") or "=" in cmd:
        return []
    if cmd == "make":
        targets = re.findall(r"^([\w-]+):", (ROOT / "Makefile").read_text() +
                             (ROOT / "workflow" / "make.mk").read_text(), re.M)
        return [f"make target {t!r} is not defined" for t in args if not t.startswith("-") and t not in targets]
    name = cmd.removeprefix(".venv/bin/")
    found = []
    if "/" in name:
        found.append(f"{cmd!r} is not .venv/bin/NAME")
    elif not (BIN / name).exists():
        found.append(f"{cmd!r}: no {name} in the environment ({BIN})")
    elif cmd == name and (activated_at is None or offset < activated_at):
        found.append(f"{cmd!r} is bare before the README says `{ACTIVATE}`: command not found in a fresh shell")
    if name in ("mpiexec", "srun"):
        rest = [a for i, a in enumerate(args) if not (a.startswith("-") or (i and args[i - 1] == "-n"))]
        return found + problems(args[args.index(rest[0]):], offset, activated_at) if rest else found
    if name == "stickslip" and args:
        if args[0] not in SUBCOMMANDS:
            found.append(f"stickslip has no subcommand {args[0]!r}")
        elif args[0] == "bench" and len(args) > 1 and args[1] not in SCRIPTS:
            found.append(f"stickslip bench has no benchmark {args[1]!r}")
        elif args[0] == "sweep":
            scene = args[1]
            if not ((ROOT / scene).exists() or scene in packaged_scenes()):
                found.append(f"scene {scene!r} is neither a repository file nor a packaged scene")
    for i, a in enumerate(args):
        value = a.split("=", 1)[-1]
        if (i and args[i - 1] in PATH_OPTIONS) or (re.search(r"\.(ya?ml|py)$", value) and "/" in value):
            if not ((ROOT / value).exists() or value in packaged_scenes()):
                found.append(f"{value!r} does not exist in the repository")
    return found


def readme_commands(text):
    activated_at = text.find(ACTIVATE) if ACTIVATE in text else None
    for offset, line in shell_blocks(text):
        for words in simple_commands(line):
            yield line, words, offset, activated_at


def test_every_command_the_readme_shows_names_an_existing_script_subcommand_and_file():
    text = (ROOT / "README.md").read_text()
    seen = {w[0] for _, w, _, _ in readme_commands(text)}
    assert {"make", ".venv/bin/stickslip", "stickslip", "mpiexec", "snakemake"} <= seen   # the parser finds them
    bad = [f"{line!r}: {p}" for line, words, offset, act in readme_commands(text)
           for p in problems(words, offset, act)]
    assert bad == []


def test_the_check_catches_bare_commands_before_the_activation_line_and_missing_files():
    """The README as it was: bare `stickslip` after a tour that used `.venv/bin/`, no activation."""
    text = ("Tour:\n\n    .venv/bin/stickslip point --json\n\nThen\n\n```sh\nstickslip sweep tiny_map --out a.nc\n"
            "mpiexec -n 4 stickslip sweep config/scenes/nope.yaml --out b.nc\nmake nothing\n```\n")
    bad = [p for _, words, offset, act in readme_commands(text) for p in problems(words, offset, act)]
    assert sum("bare before" in p for p in bad) == 3
    assert any("nope.yaml" in p for p in bad) and any("'nothing'" in p for p in bad)
    fixed = text.replace("Then\n", f"Then `{ACTIVATE}`\n").replace("nope", "fig28").replace("nothing", "run")
    assert [p for _, w, o, a in readme_commands(fixed) for p in problems(w, o, a)] == []


def test_a_packaged_scene_is_named_from_any_directory_and_an_unknown_name_lists_them(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert "tiny_map" in packaged_scenes()
    assert load_scene("tiny_map").to_yaml() == load_scene(example_scene_path()).to_yaml()
    with pytest.raises(InputError) as info:
        load_scene("tiny_mop")
    assert info.value.field == "scene" and "tiny_map" in str(info.value)
    (tmp_path / "tiny_map").write_text("not: [a scene")          # a file of that name wins
    with pytest.raises(InputError, match="YAML"):
        load_scene("tiny_map")
