"""Where the shipped data and the MJCF model live, from a checkout and from a wheel install; how a user's
text file is read."""

from __future__ import annotations

from pathlib import Path

from elisa_twin.errors import UserError

PACKAGE_DIR = Path(__file__).resolve().parents[1]     # elisa_twin/
DATA_DIR = PACKAGE_DIR / "data"
RIGS_DIR = DATA_DIR / "rigs"
SCENARIOS_DIR = DATA_DIR / "scenarios"


def mjcf_dir() -> Path:
    """The folder holding rig.xml: `elisa_twin/mjcf`, a symlink to `<checkout>/mjcf` in a checkout and a
    copy of it in a wheel install."""
    folder = PACKAGE_DIR / "mjcf"
    if not (folder / "rig.xml").is_file():
        raise UserError(f"cannot find the MJCF model: {folder / 'rig.xml'} is missing")
    return folder


def check_writable(path: str | Path, key: str = "--out") -> None:
    """UserError unless `path` (a folder or file to be made) can be written: its nearest existing ancestor
    must be a folder this process can create a file in. Nothing is created at `path` itself."""
    import tempfile
    p = Path(path).absolute()
    parent = p if p.is_dir() else p.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UserError(f"cannot write there ({parent} is not a folder)", file=str(path), key=key)
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise UserError(f"cannot write there ({exc.strerror or exc})", file=str(path), key=key) from None


def shipped_names(folder: Path) -> list[str]:
    return sorted(p.stem for p in folder.glob("*.toml"))


def resolve_data_file(ref: str | Path, folder: Path, kind: str) -> Path:
    """A shipped name (`baseline`) or a path to a TOML file: a path when it looks like one (a `.toml`
    name, a folder separator) or is a file; a folder of a shipped name's name in the working directory
    (a run's output, `--out sine-5kN-2Hz`) does not hide the shipped file."""
    text = str(ref)
    looks_like_path = text.endswith(".toml") or "/" in text or "\\" in text
    if looks_like_path or Path(text).is_file() or (Path(text).exists() and not (folder / f"{text}.toml").is_file()):
        path = Path(text)
        if not path.is_file():
            raise UserError("file not found", file=text)
        return path
    path = folder / f"{text}.toml"
    if not path.is_file():
        known = ", ".join(shipped_names(folder)) or "none"
        raise UserError(f"unknown {kind} '{text}' (shipped: {known})")
    return path


def read_text(path: str | Path, expected: str, encoding: str = "utf-8") -> str:
    """The text of a user's file (TOML, CSV), or a UserError naming the file: not found, a folder, or not
    UTF-8 text (binary bytes). `expected` says what the file should be ("a TOML file"). No newline
    translation: the parsers see the bytes as they are."""
    try:
        return Path(path).read_bytes().decode(encoding)
    except FileNotFoundError:
        raise UserError("file not found", file=str(path)) from None
    except IsADirectoryError:
        raise UserError(f"is a directory, expected {expected}", file=str(path)) from None
    except UnicodeDecodeError as exc:
        raise UserError(f"not a UTF-8 text file (byte 0x{exc.object[exc.start]:02x} at offset {exc.start}), "
                        f"expected {expected}", file=str(path)) from None
