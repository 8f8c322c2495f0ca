"""Downloading the real rigged characters (made by others) from their public sources.

The project's copies sit outside the repository, in ``shared/real_rigs``; a student's clone
fetches the same files with ``autoconnect-lite fetch-real-rigs`` (or
:func:`fetch_real_rigs`) into :func:`autoconnect_lite.paths.real_rigs_cache_dir`, where
:func:`autoconnect_lite.paths.real_rigs_dir` finds them.

Every file is the git blob, at a pinned commit, of a public repository, fetched from
``https://raw.githubusercontent.com/OWNER/REPO/COMMIT/PATH`` and checked against the sha256
in the table ``real_rigs.json`` beside this module (made from ``shared/real_rigs/
manifest.json`` by ``tools/real_rigs_table.py``). A file whose checksum differs is refused
and nothing of it is kept. Beside the files go ``manifest.json`` (the shared folder's, with
licences and counts; written last, so its presence means every file was verified) and
``LICENSES.md`` (each file's licence, attribution and source).

One file is not a plain copy: ``SimpleSkin.gltf`` was rebuilt from the text of the Khronos
file (``KhronosGroup/glTF-Sample-Models``, ``2.0/SimpleSkin/glTF-Embedded``), byte for byte
as far as could be checked (the same 3696 bytes with CRLF line ends, buffers decoding to
their declared lengths), because no download could be made when the shared copy was
assembled. It is fetched from Khronos at the pinned commit and held to the rebuilt copy's
checksum like any other file; should that checksum not match the download, the command
refuses it and says that this checksum was never compared with a download.
"""

from __future__ import annotations

import hashlib
import http.client
import json
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Iterator
from pathlib import Path

from tqdm.auto import tqdm

from ..paths import real_rigs_cache_dir
from ..runs import atomic_path

#: Where the files are downloaded from: ``{RAW_GITHUB}/OWNER/REPO/COMMIT/PATH``.
RAW_GITHUB = "https://raw.githubusercontent.com"
#: The table of files, checksums and the shared folder's manifest.
TABLE = Path(__file__).with_name("real_rigs.json")
#: Bytes read at a time.
CHUNK = 1 << 16


class ChecksumError(ValueError):
    """A downloaded file is not the one the table names (its sha256 or size differs)."""


class DownloadError(ConnectionError):
    """A file could not be downloaded: the server is unreachable, silent or refuses it."""


def load_table(path: Path | None = None) -> dict:
    """The table of real rigs (``real_rigs.json``): ``files`` and ``manifest``.

    Each of ``files`` is ``{"file", "item", "source", "sha256", "bytes"}``: the path in the
    rigs' folder, the manifest item it belongs to, its path under :data:`RAW_GITHUB`, its
    checksum and size.
    """
    return json.loads((path or TABLE).read_text())


def sha256_of(path: Path) -> str:
    """The sha256 of a file, in hex."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as f:
        while chunk := f.read(CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def source_url(entry: dict, base_url: str = RAW_GITHUB) -> str:
    """The URL of a table entry under ``base_url`` (``OWNER/REPO/COMMIT/PATH``)."""
    return f"{base_url.rstrip('/')}/{urllib.parse.quote(entry['source'])}"


def _chunks(url: str, timeout: float) -> Iterator[bytes]:
    """The body of ``url``, chunk by chunk; a network failure raises :class:`DownloadError`."""
    try:
        with urllib.request.urlopen(url, timeout=timeout) as response:
            while chunk := response.read(CHUNK):
                yield chunk
    except urllib.error.HTTPError as exc:
        raise DownloadError(f"could not download {url}: HTTP {exc.code} {exc.reason}") from None
    except urllib.error.URLError as exc:
        if isinstance(exc.reason, TimeoutError):
            raise DownloadError(f"no answer from {url} within {timeout:g} s") from None
        raise DownloadError(f"could not reach {url}: {exc.reason}") from None
    except TimeoutError:
        raise DownloadError(f"no answer from {url} within {timeout:g} s") from None
    except (OSError, http.client.HTTPException) as exc:
        raise DownloadError(f"the download of {url} broke off: {exc!r}") from None


def _download(entry: dict, item: dict, target: Path, url: str, timeout: float, bar) -> None:
    """Write ``url`` to ``target`` atomically when its sha256 and size are the entry's."""
    digest, size = hashlib.sha256(), 0
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        with tmp.open("wb") as out:
            for chunk in _chunks(url, timeout):
                size += len(chunk)
                if size > entry["bytes"]:
                    break
                digest.update(chunk)
                out.write(chunk)
                bar.update(len(chunk))
        if size > entry["bytes"] or digest.hexdigest() != entry["sha256"]:
            found = (
                f"more than the expected {entry['bytes']} bytes"
                if size > entry["bytes"]
                else f"sha256 {digest.hexdigest()} ({size} bytes), expected "
                f"{entry['sha256']} ({entry['bytes']} bytes)"
            )
            note = (
                f"; the expected checksum is that of the shared copy, {item['obtained']},"
                " never compared with a download"
                if "obtained" in item
                else ""
            )
            raise ChecksumError(
                f"refused {entry['file']} from {url}: {found}; nothing was kept{note}"
            )


def fetch_real_rigs(
    dest: Path | None = None,
    base_url: str = RAW_GITHUB,
    timeout: float = 30.0,
    progress: bool = True,
    table: dict | None = None,
) -> dict[str, str]:
    """Download the real rigs into ``dest``, checking each file's sha256.

    Files already in ``dest`` with the right checksum are kept as they are; a file there
    with another checksum is replaced. Each download is written to a temporary name and
    renamed only once its checksum is right, so ``dest`` never holds a partial or wrong
    file. When every file is there, ``LICENSES.md`` and, last, ``manifest.json`` are written.

    Parameters
    ----------
    dest : Path, optional
        The folder (made when missing); default :func:`~autoconnect_lite.paths.real_rigs_cache_dir`.
    base_url : str
        Where ``OWNER/REPO/COMMIT/PATH`` are served: :data:`RAW_GITHUB`, or a mirror.
    timeout : float
        Seconds to wait for the server to connect or to send more data.
    progress : bool
        Show a tqdm bar over the bytes to download.
    table : dict, optional
        The table (default :func:`load_table`).

    Returns
    -------
    dict
        ``{file: "fetched" or "present"}`` in the table's order.

    Raises
    ------
    ChecksumError
        A download is not the file the table names; it is not kept (nor any stale file of
        that name). Files fetched before it stay, verified.
    DownloadError
        The server is unreachable, too slow, or answers with an HTTP error.
    """
    dest = Path(dest) if dest is not None else real_rigs_cache_dir()
    table = table or load_table()
    items = {item["file"]: item for item in table["manifest"]["items"]}
    dest.mkdir(parents=True, exist_ok=True)
    status, missing = {}, []
    for entry in table["files"]:
        target = dest / entry["file"]
        if target.is_file() and sha256_of(target) == entry["sha256"]:
            status[entry["file"]] = "present"
        else:
            target.unlink(missing_ok=True)  # a stale or damaged copy: never left behind
            missing.append(entry)
    total = sum(e["bytes"] for e in missing)
    with tqdm(
        total=total,
        desc="fetch-real-rigs",
        unit="B",
        unit_scale=True,
        disable=not (progress and missing),
    ) as bar:
        for entry in missing:
            url = source_url(entry, base_url)
            _download(entry, items[entry["item"]], dest / entry["file"], url, timeout, bar)
            status[entry["file"]] = "fetched"
    with atomic_path(dest / "LICENSES.md") as tmp:
        tmp.write_text(licenses_text(table))
    with atomic_path(dest / "manifest.json") as tmp:
        tmp.write_text(json.dumps(table["manifest"], indent=1))
    return {e["file"]: status[e["file"]] for e in table["files"]}


def licenses_text(table: dict) -> str:
    """``LICENSES.md``: each file's licence, attribution and source, and the checksums."""
    files = {}
    for entry in table["files"]:
        files.setdefault(entry["item"], []).append(entry)
    lines = [
        "# Real rigged characters: sources and licences",
        "",
        "None of these files were made by the autoconnect-lite team. Each is the file of the",
        "public repository below at the pinned commit, downloaded by `autoconnect-lite",
        "fetch-real-rigs` and checked against the sha256 kept in the library",
        "(`autoconnect_lite/io/real_rigs.json`). Keep this file with them: the CC BY files",
        "ask for their attribution wherever they are shown or shared.",
        "",
        "| file | licence | attribution | source (repository @ commit: path) |",
        "|---|---|---|---|",
    ]
    notes = []
    for item in table["manifest"]["items"]:
        for entry in files[item["file"]]:
            owner, repo, commit, path = entry["source"].split("/", 3)
            lines.append(
                f"| `{entry['file']}` | {item['license']} | {item['attribution'] or 'none'} | "
                f"[{owner}/{repo} @ {commit[:8]}: `{path}`]({source_url(entry)}) |"
            )
        if "obtained" in item:
            notes.append(
                f"- `{item['file']}`: the project's shared copy was {item['obtained']}; the "
                "file here has that copy's sha256."
            )
        if "verified_against" in item:
            notes.append(f"- `{item['file']}`: cross-checked: {item['verified_against']}.")
    lines += ["", "Notes:", "", *notes, "", "SHA-256:", ""]
    lines += ["```", *(f"{e['sha256']}  {e['file']}" for e in table["files"]), "```"]
    return "\n".join(lines) + "\n"
