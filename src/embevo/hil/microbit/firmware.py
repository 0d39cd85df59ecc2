"""`embevo firmware --board microbit`: the micro:bit hex with embevo's board program.

The hex is the BBC micro:bit v1 MicroPython runtime that PyPI `uflash` 1.3.0 bundles,
with a two-line main.py as its script, and the board's modules (`MODULES`, minified:
`minify`) as files in the micro:bit's filesystem, written straight into the hex
(`filesystem_image`): that firmware compiles every module on the board in about 9.5 KB of
heap, so nothing of a loader may stay on it.
"""

from __future__ import annotations

import ast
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
# The files of the board's filesystem: the resident module, then the overlays.
MODULES = (
    "m.py",
    "a.py",
    "k.py",
    "step.py",
    "j.py",
    "w.py",
    "loop.py",
    "boot.py",
    "init.py",
    "seed.py",
    "lists.py",
    "make.py",
    "resume.py",
    "replay.py",
)
# The modules of functions (their functions' own names are not the board's globals); the
# rest are overlays, plain statements.
FUNCTIONS = MODULES[:7]
# The micro:bit v1 filesystem of this runtime (MicroPython 1.0.1, measured in QEMU): 152
# chunks of 128 bytes from the first page after the runtime (UICR: runtime end page 227 of
# 1 KB) to 2 KB below the script at 0x3e000. A chunk is a marker byte (0xFE: a file's
# first chunk, else the index of the chunk before it; 0xFF unused), 126 bytes of data and
# the index of the next chunk (0xFF: none). A file's first chunk starts its data with the
# length of the data in its last chunk (counted from the chunk's data start), the name's
# length and the name.
FS_START = 0x38C00
FS_END = 0x3D800
CHUNK = 128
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
    of growing between the code of the modules. Before them, a tuple of the modules' short
    strings: the board's compiler keeps a string of at most 10 characters for good (an
    interned qstr), so that they all go to the bottom of the heap too, and no compile later
    grows the table of qstrs in the middle of the free heap."""
    lines = ["=".join(chunk) + "=None\n" for chunk in _chunks(sorted(board_globals(modules)), 8)]
    return "".join(lines)  # (a few items a line: a long line takes more heap to compile)


def short_strings(modules: dict[str, str]) -> set[str]:
    """The string and bytes literals of at most 10 characters in `modules`, as written."""
    found: set[str] = set()
    for text in modules.values():
        for tok in _tokens(text):
            if tok.type == tokenize.STRING:
                value = ast.literal_eval(tok.string)
                if len(value) <= 10:
                    found.add(tok.string)
    return found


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
    """A short name for each file of the board's filesystem (`names`: a short name costs
    the board's heap less): the first letter of its name, or the next free one."""
    short: dict[str, str] = {}
    for name in (NAMES, *MODULES):
        letter = name[0]
        while letter in short.values():
            letter = chr(ord(letter) + 1) if letter != "z" else "A"
        short[name] = letter
    return short


def board_files(*, minified: bool = True) -> dict[str, str]:
    """The files of the board's filesystem by name: its modules and names.py, minified
    (with short file names) as in the hex, or as written."""
    sources = {name: (BOARD / name).read_text() for name in MODULES}
    if not minified:
        return {NAMES: names_module(sources), **sources}
    names = program_names()
    files = file_names()
    sources = {name: minify(text, names=names, files=files) for name, text in sources.items()}
    return {files[NAMES]: names_module(sources)} | {files[n]: t for n, t in sources.items()}


def program_names() -> dict[str, str]:
    """The short names of the board program's own names (main.py's and its modules')."""
    return short_names([(BOARD / name).read_text() for name in (ENTRY, *MODULES)])


def board_script() -> str:
    """The main.py that goes into the hex as its script."""
    return minify((BOARD / ENTRY).read_text(), names=program_names(), files=file_names())


def filesystem_image(files: dict[str, bytes]) -> bytes:
    """The bytes of the micro:bit's filesystem (FS_START to FS_END) holding `files`."""
    image = bytearray(b"\xff" * (FS_END - FS_START))
    index = 1  # the next free chunk (numbered from 1)
    for name, data in files.items():
        body = bytes([0, len(name)]) + name.encode("ascii") + data
        pieces = [body[k : k + CHUNK - 2] for k in range(0, len(body), CHUNK - 2)]
        if (index - 1 + len(pieces)) * CHUNK > len(image):
            raise EmbevoError(
                f"the board program does not fit the micro:bit's filesystem ({len(image)} bytes)"
            )
        first = (index - 1) * CHUNK
        for k, piece in enumerate(pieces):
            at = (index - 1) * CHUNK
            image[at] = 0xFE if k == 0 else index - 1
            image[at + 1 : at + 1 + len(piece)] = piece
            if k + 1 < len(pieces):
                image[at + CHUNK - 1] = index + 1
            index += 1
        image[first + 1] = len(pieces[-1])
    return bytes(image)


def used_chunks(image: bytes) -> bytes:
    """The chunks of a filesystem image that hold files (they come first). The hex holds
    only these: QEMU's loader writes the hex again at every reset of the emulated board,
    and the board's own files (its journal) must survive that, in the chunks the hex does
    not hold (an erased board's: 0xFF)."""
    end = len(image.rstrip(b"\xff"))
    return image[: end + -end % CHUNK]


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


def board_hex(uflash) -> str:
    """The hex: uflash's runtime, its script (main.py) and the filesystem's chunks with the
    board's modules (placed before the runtime's UICR records, as uflash places the
    script)."""
    script = board_script().encode("ascii")
    if len(script) > MAX_SCRIPT:
        raise EmbevoError(f"the board's main.py is {len(script)} bytes, uflash takes {MAX_SCRIPT}")
    lines = uflash.embed_hex(uflash._RUNTIME, uflash.hexlify(script)).splitlines()
    files = {name: text.encode("ascii") for name, text in board_files().items()}
    at = lines.index(":020000041000EA")  # the UICR's extended address record
    fs = hex_records(FS_START, used_chunks(filesystem_image(files)))
    return "\n".join(lines[:at] + fs + lines[at:]) + "\n"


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
    text = board_hex(_uflash())
    out.mkdir(parents=True, exist_ok=True)
    target = out / HEX_NAME
    target.write_text(text)
    return target
