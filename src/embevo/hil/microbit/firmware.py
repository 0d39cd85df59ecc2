"""`embevo firmware --board microbit`: the micro:bit hex with embevo's board program.

The hex is the BBC micro:bit v1 MicroPython runtime that PyPI `uflash` 1.3.0 bundles,
with a main.py (at most 8188 bytes, uflash's limit). That firmware compiles every module
on the board, and compiling the whole program at once takes more than its 9.4 KB of heap
(the parse tree of a module is on the heap until it is compiled). So main.py is a small
loader (`LOADER`) followed by the board's modules (`MODULES`, minified: `minify`) as
comment lines, which the compiler skips: at every boot the loader copies them from the
flash into files and imports them one by one.
"""

from __future__ import annotations

import builtins
import io
import keyword
import string
import tokenize
from collections import Counter
from pathlib import Path

from embevo.errors import EmbevoError

BOARD = Path(__file__).resolve().parent / "board"  # the board program's modules
# Every module, the ones imported at boot first and in their order (init and finish are
# compiled when needed: board.run).
MODULES = (
    "step.py",
    "board.py",
    "start.py",
    "init.py",
    "make.py",
    "rnd.py",
    "tell.py",
    "ask.py",
    "hall.py",
    "journal.py",
    "finish.py",
)
BOOT = MODULES[:2]
# main.py's code: copy every "#@NAME" section of this script (in the flash, after the
# script's length at 0x3e002) into the file NAME, each line without its "#", then run.
LOADER = """
from machine import mem8
N = %r
a = 0x3E004
e = a + mem8[a - 2] + 256 * mem8[a - 1]
b = bytearray()
f = None
i = 0
while a < e:
    c = mem8[a]
    a += 1
    if c != 10:
        b.append(c)
        continue
    if b[:2] == b"#@":
        if f:
            f.close()
        f = open(N[i], "wb")
        i += 1
    elif f and b[:1] == b"#":
        f.write(b[1:] + b"\\n")
    b = bytearray()
f.close()
del a, b, c, e, f, i, N, mem8
%s
board.main()
"""
HEX_NAME = "embevo-microbit.hex"
UFLASH_VERSION = "1.3.0"  # 2.x hexes (universal V1 + V2) do not boot in QEMU's micro:bit
MAX_SCRIPT = 8188  # uflash's limit for an embedded main.py


def _joins(left: str, right: str) -> bool:
    """Whether two tokens need a space between them to stay two tokens."""
    return (left[-1].isalnum() or left[-1] == "_") and (right[0].isalnum() or right[0] in "_'\"")


# Statements that open a block: never joined with ";".
COMPOUND = {
    "if",
    "elif",
    "else",
    "for",
    "while",
    "try",
    "except",
    "finally",
    "def",
    "class",
    "with",
}
# Attribute names of the builtin types and files the board uses: never renamed (a renamed
# method `close` of its own would rename `f.close` too).
BUILTIN_ATTRIBUTES = {
    name
    for kind in (
        list,
        tuple,
        bytes,
        bytearray,
        str,
        dict,
        int,
        float,
        io.BufferedReader,
        io.TextIOWrapper,
    )
    for name in dir(kind)
}


def _tokens(source: str) -> list[tokenize.TokenInfo]:
    return [
        t
        for t in tokenize.generate_tokens(io.StringIO(source).readline)
        if t.type not in (tokenize.COMMENT, tokenize.NL, tokenize.ENCODING)
    ]


def short_names(sources: list[str]) -> dict[str, str]:
    """A one- or two-letter name for each of the program's own names, the most used first.

    The program's own names: every name but keywords, builtins, dunders, the names an
    import line mentions, and attribute names it never defines (``.readline``, ``.pack``:
    those of modules and builtin types). It defines an attribute by assigning
    ``self.NAME`` or with a ``def`` in a class.
    """
    tokens = [t for source in sources for t in _tokens(source)]
    imported: set[str] = set()
    defined: set[str] = set()
    after_dot: set[str] = set()
    line_start = True
    in_import = False
    for k, tok in enumerate(tokens):
        if tok.type == tokenize.NAME:
            if line_start:
                in_import = tok.string in ("import", "from")
            if in_import:
                imported.add(tok.string)
            prev = tokens[k - 1].string if k else ""
            if prev == ".":
                after_dot.add(tok.string)
                nxt = tokens[k + 1].string if k + 1 < len(tokens) else ""
                if nxt in ("=", "+=", "-="):
                    defined.add(tok.string)
            if prev == "def":
                defined.add(tok.string)
        line_start = tok.type in (
            tokenize.NEWLINE,
            tokenize.INDENT,
            tokenize.DEDENT,
            tokenize.ENDMARKER,
        )
    # A name of its own that a builtin type also has (`tell`) stays as it is.
    # And a name that the program also spells as a string (`load("tell")["tell"]`) stays.
    spelled = {t.string.strip("\"'") for t in tokens if t.type == tokenize.STRING}
    keep = set(keyword.kwlist) | set(dir(builtins)) | imported | BUILTIN_ATTRIBUTES | spelled
    keep.add("main")
    keep |= after_dot - defined
    counts = Counter(
        t.string
        for t in tokens
        if t.type == tokenize.NAME and t.string not in keep and not t.string.startswith("__")
    )
    letters = string.ascii_letters
    candidates = [c for c in letters] + [a + b for a in letters for b in letters + string.digits]
    candidates = [c for c in candidates if c not in keep and not keyword.iskeyword(c)]
    return {name: candidates[k] for k, (name, _) in enumerate(counts.most_common())}


def minify(source: str, *, names: dict[str, str] | None = None) -> str:
    """`source` without comments, blank lines and docstring-only lines, indented by one
    space per level, with spaces only where two tokens would otherwise merge, and its
    names replaced as `names` says (`short_names`)."""
    tokens = _tokens(source)
    names = names or {}
    lines: list[str] = []
    line: list[tokenize.TokenInfo] = []
    depth = 0
    joinable = False  # may the next simple statement go on the last line (after ";")?
    for tok in tokens:
        if tok.type == tokenize.NAME and tok.string in names:
            tok = tok._replace(string=names[tok.string])
        if tok.type == tokenize.INDENT:
            depth += 1
            joinable = False
        elif tok.type == tokenize.DEDENT:
            depth -= 1
            joinable = False
        elif tok.type in (tokenize.NEWLINE, tokenize.ENDMARKER):
            if line and not (len(line) == 1 and line[0].type == tokenize.STRING):
                text = line[0].string
                for prev, tok_ in zip(line, line[1:], strict=False):
                    text += (" " if _joins(prev.string, tok_.string) else "") + tok_.string
                compound = line[0].string in COMPOUND or text.endswith(":")
                indent = len(lines[-1]) - len(lines[-1].lstrip(" ")) if lines else -1
                if not compound and joinable and indent == depth:
                    lines[-1] += ";" + text
                    line = []
                    continue
                lines.append(" " * depth + text)
                joinable = not compound
            line = []
        else:
            line.append(tok)
    return "\n".join(lines) + "\n"


def board_modules() -> dict[str, str]:
    """The board's modules, minified, by file name (one name map for all)."""
    sources = [(BOARD / name).read_text() for name in MODULES]
    names = short_names(sources)
    return {
        name: minify(source, names=names) for name, source in zip(MODULES, sources, strict=True)
    }


def board_script() -> str:
    """The main.py that goes into the hex: the loader, then the modules as comments."""
    # Every module imported from main.py, in order: an import inside an import nests the
    # compiler's recursion, and the micro:bit's stack is small.
    imports = "\n".join("import " + name[:-3] for name in BOOT)
    parts = [minify(LOADER % (MODULES, imports))]
    for name, text in board_modules().items():
        parts.append(f"#@{name}\n" + "".join(f"#{line}\n" for line in text.splitlines()))
    return "".join(parts)


def _uflash():
    try:
        import uflash
    except ImportError:
        raise EmbevoError(
            f"--board microbit needs uflash {UFLASH_VERSION}"
            f" (pip install 'embevo[microbit]' or uflash=={UFLASH_VERSION})"
        ) from None
    if getattr(uflash, "get_version", lambda: "?")() != UFLASH_VERSION:
        raise EmbevoError(
            f"--board microbit needs uflash {UFLASH_VERSION} (its V1 runtime), found"
            f" {uflash.get_version()}: pip install uflash=={UFLASH_VERSION}"
        )
    return uflash


def write_hex(out: str | Path) -> Path:
    """Write `out`/embevo-microbit.hex; returns its path."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise EmbevoError(f"--out: {out} is a file, expected a folder")
    uflash = _uflash()
    script = board_script().encode("ascii")
    if len(script) > MAX_SCRIPT:
        raise EmbevoError(f"the board program is {len(script)} bytes, uflash takes {MAX_SCRIPT}")
    out.mkdir(parents=True, exist_ok=True)
    target = out / HEX_NAME
    target.write_text(uflash.embed_hex(uflash._RUNTIME, uflash.hexlify(script)))
    return target
