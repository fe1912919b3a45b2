#!/usr/bin/env python3
"""Parses, without playing, every gst-launch-1.0 line of the documentation.

The lines come from the element docs (the `|[ ... ]|` blocks of the SECTION:element-* comment at
the top of plugins/*/gst*.cpp), README.md and docs/**/*.md (fenced code blocks, and inline code
that starts with gst-launch-1.0). Lines are joined at trailing backslashes and split into argv as
the shell does; what gst-launch-1.0 would get is handed to gst_parse_launchv() with
GST_PARSE_FLAG_FATAL_ERRORS by PARSE_LAUNCH, so an unknown element, an unknown property, a bad
property value or a link that cannot be made fails the test.

Rules for what a reader fills in:
- `$PWD` and `$OLDPWD` (the repository root in the docs) become the source root; a line with any
  other shell variable (`gst-launch-1.0 $P`, built by a loop) is skipped, and listed.
- A `...` token stands for more branches like the one before it and is dropped; a line that
  leaves out its upstream (`gst-launch-1.0 ... ! tiskelenc`) is skipped, and listed.
- Shell operators and comments end the line (`| grep`, `2>&1`, `&`, `;`, `# ...`).
- Placeholders in capitals (`location=FILE`, `host=SENDER`) are parsed as written: they must be
  valid values of their property (strings are; write a sample number, `port=5000`, not `PORT`).
- Every element must exist: those the docs use come from this plugin and from the plugin sets
  that scripts/install-deps.sh installs. An element of a plugin it does not install belongs in
  OPTIONAL_ELEMENTS (empty today), and its lines are then skipped with a message when it is
  absent.

Usage: launch_lines.py SOURCE_ROOT PARSE_LAUNCH
"""

import pathlib
import re
import shlex
import subprocess
import sys
import tempfile

# Elements of plugins that scripts/install-deps.sh does not install: skipped when absent.
OPTIONAL_ELEMENTS = set()

ENV_ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=")
SHELL_OPERATOR = re.compile(r"^(\||\|\||&&|&|;|#.*|\d*[<>].*)$")
VARIABLE = re.compile(r"\$(\{[A-Za-z_][A-Za-z0-9_]*\}|[A-Za-z_][A-Za-z0-9_]*)")


class Line:
    def __init__(self, where, text):
        self.where = where  # "file:line"
        self.text = text  # the launch line as written, continuations joined


def runs_gst_launch(text):
    """gst-launch-1.0 with a pipeline, after optional VAR=value assignments (not the bare name)."""
    words = text.split()
    while words and ENV_ASSIGNMENT.match(words[0]):
        words.pop(0)
    if not words or words[0] != "gst-launch-1.0":
        return False
    return any(not w.startswith("-") for w in words[1:])


def join_continuations(numbered):
    """(line number, text) pairs -> logical lines, joined at trailing backslashes."""
    out, start, parts = [], None, []
    for number, text in numbered:
        if start is None:
            start = number
        if text.endswith("\\"):
            parts.append(text[:-1])
            continue
        parts.append(text)
        out.append((start, "".join(parts)))
        start, parts = None, []
    if parts:
        out.append((start, "".join(parts)))
    return out


def launch_lines_in(numbered, path):
    """Logical lines that run gst-launch-1.0 (after optional VAR=value assignments)."""
    found = []
    for number, text in join_continuations(numbered):
        if runs_gst_launch(text):
            found.append(Line(f"{path}:{number}", text.strip()))
    return found


def from_plugin(path, rel):
    """The `|[ ... ]|` blocks of the file's SECTION:element-* comment."""
    lines = path.read_text(encoding="utf-8").splitlines()
    start = next((i for i, l in enumerate(lines) if "SECTION:element-" in l), None)
    if start is None:
        return []
    block, found = None, []
    for i in range(start, len(lines)):
        line = lines[i]
        if line.strip().startswith("*/"):
            break
        text = re.sub(r"^\s*\* ?", "", line)
        if text.startswith("|["):
            block = []
        elif text.startswith("]|"):
            found += launch_lines_in(block or [], rel)
            block = None
        elif block is not None:
            block.append((i + 1, text))
    return found


def from_markdown(path, rel):
    """Fenced code blocks, and inline code spans that start with gst-launch-1.0."""
    lines = path.read_text(encoding="utf-8").splitlines()
    found, block, fence, prose = [], None, None, []

    def inline_spans():
        # Code spans may run over line breaks within a paragraph.
        text = "\n".join(t for _, t in prose)
        for m in re.finditer(r"`([^`]+)`", text):
            span = " ".join(m.group(1).split())
            if runs_gst_launch(span):
                number = prose[0][0] + text[: m.start()].count("\n")
                found.append(Line(f"{rel}:{number}", span))

    for i, line in enumerate(lines):
        stripped = line.strip()
        if block is None:
            m = re.match(r"^(`{3,}|~{3,})", stripped)
            if m:
                inline_spans()
                prose = []
                block, fence = [], m.group(1)
            elif stripped == "":
                inline_spans()
                prose = []
            else:
                prose.append((i + 1, line))
        elif stripped.startswith(fence):
            found += launch_lines_in(block, rel)
            block = None
        else:
            block.append((i + 1, line))
    inline_spans()
    return found


def argv_of(line, root):
    """What gst-launch-1.0 would receive as its pipeline description, or (None, reason)."""
    text = line.text
    for name in ("PWD", "OLDPWD"):
        text = re.sub(r"\$(\{" + name + r"\}|" + name + r"\b)", str(root), text)
    unknown = VARIABLE.findall(text)
    if unknown:
        return None, "shell variable " + ", ".join("$" + v.strip("{}") for v in unknown)
    words = shlex.split(text)
    while words and ENV_ASSIGNMENT.match(words[0]):
        words.pop(0)
    words.pop(0)  # gst-launch-1.0
    while words and words[0].startswith("-"):
        words.pop(0)  # -m, -q, -v, -e
    for i, w in enumerate(words):
        if SHELL_OPERATOR.match(w):
            words = words[:i]
            break
    if words and words[0] == "...":
        return None, "the upstream is left out (...)"
    words = [w for w in words if w != "..."]
    return words, None


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    root = pathlib.Path(sys.argv[1]).resolve()
    parse_launch = str(pathlib.Path(sys.argv[2]).resolve())

    lines, files = [], set()
    for path in sorted(root.glob("plugins/*/gst*.cpp")):
        lines += from_plugin(path, path.relative_to(root))
    for path in [root / "README.md"] + sorted((root / "docs").glob("**/*.md")):
        lines += from_markdown(path, path.relative_to(root))

    records, skipped = [], []
    for line in lines:
        words, reason = argv_of(line, root)
        if words is None:
            skipped.append((line, reason))
            continue
        records.append("\x1f".join([line.where] + words))
        files.add(line.where.rsplit(":", 1)[0])

    # Parsing makes the elements but opens nothing; run it where a stray file would not matter.
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run([parse_launch], input="\n".join(records) + "\n", text=True,
                              capture_output=True, cwd=tmp)
    sys.stderr.write(done.stderr)
    failed, missing = 0, []
    for out in done.stdout.splitlines():
        where, status, *rest = out.split("\t")
        if status == "ok":
            continue
        if status == "no-element" and rest[0] in OPTIONAL_ELEMENTS:
            missing.append((where, rest[0]))
            continue
        failed += 1
        print(f"FAIL: {where}: {rest[-1]}")
        print(f"      {next(l.text for l in lines if l.where == where)}")
    for where, element in missing:
        print(f"skipped {where}: element '{element}' is not installed")
    for line, reason in skipped:
        print(f"skipped {line.where}: {reason}")
    parsed = len(records) - failed - len(missing)
    print(f"parsed {parsed} launch lines from {len(files)} files; {failed} failed, "
          f"{len(skipped) + len(missing)} of {len(lines)} skipped")
    if done.returncode not in (0, 1):
        print(f"FAIL: {parse_launch} exited with {done.returncode}")
        return 1
    if not records:
        print("FAIL: no launch line found")
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
