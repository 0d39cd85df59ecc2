"""`embevo firmware --board microbit`: the micro:bit hex with embevo's board program.

The hex is the BBC micro:bit v1 MicroPython runtime that PyPI `uflash` 1.3.0 bundles, with
embevo's main.py as its script, and the board's modules (`MODULES`, minified: `minify`)
after that script in the same flash region (`script_region`), with install.py at its end.
A board just flashed stops at its first missing file and opens its REPL, where the host
types `INSTALL` (link.py), which runs install.py: it copies the modules into the
filesystem and resets the board. That firmware compiles every module on the board in
about 9.5 KB of heap, so nothing of a loader may stay on it.

Why not put the files in the filesystem's own flash, as tools do for a real micro:bit:
QEMU's loader writes the whole hex again at every reset of the emulated board, and that
firmware's filesystem compacts itself by moving every chunk one page (1 KB) up or down.
After such a move a reset wrote the program's chunks over whatever lay there then (the
journal, or the moved program) and the board no longer booted. The script region is never
part of the filesystem, so writing it again changes nothing.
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
ENTRY = "main.py"  # the script in the hex: it imports the resident module
INSTALLER = "install.py"  # typed at a first boot's REPL (INSTALL): at the region's end
# The files of the board's filesystem, each with its name there (a letter: a short name
# costs the board's heap less): the resident modules, then the overlays.
MODULES = {
    "base.py": "m",
    "ask.py": "a",
    "tell.py": "k",
    "step.py": "s",
    "journal.py": "j",
    "messages.py": "w",
    "loop.py": "l",
    "boot.py": "b",
    "init.py": "i",
    "seed.py": "t",
    "lists.py": "o",
    "make.py": "p",
    "resume.py": "r",
    "restore.py": "c",
    "restore_genes.py": "d",
    "restore_hall.py": "e",
    "snapshot.py": "f",
    "snapshot_hall.py": "g",
    "replay.py": "u",
}
NAMES_LETTER = "n"  # names.py's (NAMES)
# The board's data files, as the modules spell them (the hall's genomes: "hil_h%d" % n),
# and their names in the hex's modules: capital letters, distinct from the modules'.
DATA_FILES = {
    "hil_in": "I",
    "hil_ja": "J",
    "hil_jb": "K",
    "hil_sa": "S",
    "hil_sb": "T",
    "hil_h%d": "H%d",
}
# The modules of functions (their functions' own names are not the board's globals); the
# rest are overlays, plain statements.
FUNCTIONS = tuple(MODULES)[:7]
HEX_NAME = "embevo-microbit.hex"
UFLASH_VERSION = "1.3.0"  # 2.x hexes (universal V1 + V2) do not boot in QEMU's micro:bit
# The runtime's script region: "MP", the script's length (2 bytes, little-endian), the
# script; the runtime runs it at every boot, and the flash after it is embevo's.
SCRIPT_REGION = 0x3E000
FLASH_END = 0x40000  # the end of the nRF51822's 256 KB
SCRIPT_REGION_SIZE = FLASH_END - SCRIPT_REGION
# install.py's place: the region's last 512 bytes.
INSTALLER_AT = 0x3FE00
INSTALLER_SIZE = FLASH_END - INSTALLER_AT
# The line that the host types at the REPL of a board just flashed (its main.py stops at a
# missing file): it runs install.py from the flash.
INSTALL = (
    f"import machine;exec(bytes(machine.mem8[a] for a in range({INSTALLER_AT:#x}, {FLASH_END:#x})))"
)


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


def minify(
    source: str, *, names: dict[str, str] | None = None, files: dict[str, str] | None = None
) -> str:
    """`source` without comments, blank lines and docstring-only lines, indented by one
    space per level, with spaces only where two tokens would otherwise merge, and its
    names replaced as `names` says (`short_names`), and the file names it spells as
    strings as `files` says."""
    tokens = _tokens(source)
    names = names or {}
    files = files or {}
    lines: list[str] = []
    line: list[tokenize.TokenInfo] = []
    depth = 0
    joinable = False  # may the next simple statement go on the last line (after ";")?
    for tok in tokens:
        if tok.type == tokenize.NAME and tok.string in names:
            tok = tok._replace(string=names[tok.string])
        elif tok.type == tokenize.STRING and tok.string[1:-1] in files:
            tok = tok._replace(string=repr(files[tok.string[1:-1]]))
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


NAMES = "names.py"


def names_module(modules: dict[str, str]) -> str:
    """names.py, which main.py runs first: every global name of the board's namespace (the
    names that its modules bind outside a function, or declare global in one) set to None,
    so that the namespace's table is made once, at boot, at the bottom of the heap, instead
    of growing between the code of the modules."""
    lines = ["=".join(chunk) + "=None\n" for chunk in _chunks(sorted(board_globals(modules)), 8)]
    return "".join(lines)  # (a few items a line: a long line takes more heap to compile)


def _chunks(items: list[str], size: int) -> list[list[str]]:
    return [items[k : k + size] for k in range(0, len(items), size)]


def board_globals(modules: dict[str, str]) -> set[str]:
    """The global names of the board's namespace (see `names_module`)."""
    bound: set[str] = set()
    for text in modules.values():
        tokens = _tokens(text)
        depth = 0
        function = None  # the depth of the `def` whose body this is (None: outside one)
        in_global = in_import = False
        for k, tok in enumerate(tokens):
            if tok.type == tokenize.INDENT:
                depth += 1
            elif tok.type == tokenize.DEDENT:
                depth -= 1
                if function is not None and depth <= function:
                    function = None
            elif tok.type == tokenize.NEWLINE or tok.string == ";":
                in_global = in_import = False
            if tok.string in ("import", "from"):
                in_import = True
            if tok.string == "def" and function is None:
                function = depth
            if tok.type != tokenize.NAME or keyword.iskeyword(tok.string):
                in_global = in_global or tok.string == "global"
                continue
            after = tokens[k + 1].string if k + 1 < len(tokens) else ""
            before = tokens[k - 1].string if k else ""
            defines = before == "import" or (before == "," and in_import)
            defines = defines or (before == "def" and function == depth)
            binds = before != "." and (after in ("=", "+=", "-=", ",") or before == "for")
            inside = function is not None and (depth > function or before != "def")
            if (in_global or defines or (binds and not inside)) and tok.string not in dir(builtins):
                bound.add(tok.string)
    return bound


def file_names() -> dict[str, str]:
    """The name in the board's filesystem of each of its files (`MODULES`, and names.py)."""
    return {NAMES: NAMES_LETTER, **MODULES}


def _renamed() -> dict[str, str]:
    """The file names that the minified modules spell short (`file_names`, `DATA_FILES`)."""
    return {**file_names(), **DATA_FILES}


def board_files(*, minified: bool = True) -> dict[str, str]:
    """The files of the board's filesystem by name: its modules and names.py, minified
    (with short file names) as in the hex, or as written."""
    sources = {name: (BOARD / name).read_text() for name in MODULES}
    if not minified:
        return {NAMES: names_module(sources), **sources}
    names = program_names()
    files = file_names()
    sources = {name: minify(text, names=names, files=_renamed()) for name, text in sources.items()}
    return {files[NAMES]: names_module(sources)} | {files[n]: t for n, t in sources.items()}


def program_names() -> dict[str, str]:
    """The short names of the board program's own names (main.py's and its modules')."""
    return short_names([(BOARD / name).read_text() for name in (ENTRY, *MODULES)])


def board_script() -> str:
    """The main.py that goes into the hex as its script."""
    return minify((BOARD / ENTRY).read_text(), names=program_names(), files=_renamed())


def installer() -> str:
    """install.py, minified, as at the end of the hex's script region."""
    return minify((BOARD / INSTALLER).read_text(), names=program_names(), files=_renamed())


def script_region(script: bytes, files: dict[str, bytes], install: bytes) -> bytes:
    """The script region's bytes: the runtime's header and `script`, then `files` as
    install.py reads them (for each, its name's length, its name, its size in 2 bytes,
    little-endian, and its bytes; a 0 byte ends them), then unused flash (0xFF), then
    `install` in the region's last `INSTALLER_SIZE` bytes, after blank lines."""
    region = b"MP" + len(script).to_bytes(2, "little") + script
    for name, data in files.items():
        region += bytes([len(name)]) + name.encode("ascii") + len(data).to_bytes(2, "little")
        region += data
    region += b"\0"
    room = INSTALLER_AT - SCRIPT_REGION
    if len(region) > room or len(install) > INSTALLER_SIZE:
        raise EmbevoError(
            f"the board program ({len(region)} bytes with its main.py, and an installer of"
            f" {len(install)}) does not fit the micro:bit's script region ({room} bytes, and"
            f" {INSTALLER_SIZE} for the installer)"
        )
    return region.ljust(room, b"\xff") + install.rjust(INSTALLER_SIZE, b"\n")


def hex_records(address: int, data: bytes) -> list[str]:
    """`data` at `address` as Intel hex records (16 bytes each)."""

    def record(body: bytes) -> str:
        return ":" + (body + bytes([-sum(body) & 0xFF])).hex().upper()

    lines: list[str] = []
    upper = None
    for k in range(0, len(data), 16):
        at = address + k
        if at >> 16 != upper:
            upper = at >> 16
            lines.append(record(bytes([2, 0, 0, 4, upper >> 8, upper & 0xFF])))
        piece = data[k : k + 16]
        lines.append(record(bytes([len(piece), (at >> 8) & 0xFF, at & 0xFF, 0]) + piece))
    return lines


def board_region() -> bytes:
    """The hex's script region: main.py, the board's files (names.py, the first that
    main.py reads, last: install.py writes them in this order) and install.py."""
    script = board_script().encode("ascii")
    files = {name: text.encode("ascii") for name, text in board_files().items()}
    files = dict(reversed(files.items()))
    return script_region(script, files, installer().encode("ascii"))


def board_hex(uflash) -> str:
    """The hex: uflash's runtime with the script region (`board_region`) where uflash
    places a script, before the runtime's UICR records."""
    records = hex_records(SCRIPT_REGION, board_region())
    return uflash.embed_hex(uflash._RUNTIME, "\n".join(records))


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


def microbit_hex() -> str:
    """The hex's text (needs uflash 1.3.0)."""
    return board_hex(_uflash())


def write_hex(out: str | Path) -> Path:
    """Write `out`/embevo-microbit.hex; returns its path."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise EmbevoError(f"--out: {out} is a file, expected a folder")
    text = microbit_hex()
    out.mkdir(parents=True, exist_ok=True)
    target = out / HEX_NAME
    target.write_text(text)
    return target
