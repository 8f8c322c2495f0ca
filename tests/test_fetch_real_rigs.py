"""``autoconnect-lite fetch-real-rigs``: the real rigs reach a student's clone, checked.

The table of sources and checksums is held to ``../shared/real_rigs`` (skipped when absent);
downloads run against a loopback HTTP server serving a temporary folder laid out as
``OWNER/REPO/COMMIT/PATH`` (no real network).
"""

from __future__ import annotations

import functools
import hashlib
import http.server
import json
import re
import socket
import threading

import pytest
from conftest import load_tool

from autoconnect_lite.cli import main
from autoconnect_lite.io import load_character, real_rigs
from autoconnect_lite.io.real_rigs import (
    ChecksumError,
    DownloadError,
    fetch_real_rigs,
    load_table,
    sha256_of,
    source_url,
)
from autoconnect_lite.paths import real_rigs_cache_dir, real_rigs_dir, shared_dir


@pytest.fixture
def shared_rigs():
    shared = shared_dir()
    if shared is None or not (shared / "real_rigs").is_dir():
        pytest.skip("../shared/real_rigs is absent: the table is checked against that folder")
    return shared / "real_rigs"


# ---------------------------------------------------------------------- the table
def test_table_is_the_one_made_from_the_shared_manifest(shared_rigs):
    manifest = json.loads((shared_rigs / "manifest.json").read_text())
    made = load_tool("real_rigs_table").table(manifest)
    assert made == load_table()
    assert json.dumps(made, indent=1) + "\n" == real_rigs.TABLE.read_text()


def test_table_checksums_match_every_shared_file(shared_rigs):
    files = load_table()["files"]
    on_disk = {
        p.relative_to(shared_rigs).as_posix()
        for p in shared_rigs.rglob("*")
        if p.is_file() and p.name not in ("README.md", "manifest.json")
    }
    assert {e["file"] for e in files} == on_disk
    for entry in files:
        path = shared_rigs / entry["file"]
        assert sha256_of(path) == entry["sha256"], entry["file"]
        assert path.stat().st_size == entry["bytes"], entry["file"]


def test_every_source_is_a_file_at_a_pinned_commit():
    table = load_table()
    items = {item["file"]: item for item in table["manifest"]["items"]}
    for entry in table["files"]:
        owner, repo, commit, path = entry["source"].split("/", 3)
        item = items[entry["item"]]
        assert f"{owner}/{repo}" == item["source_repo"] and commit == item["source_commit"]
        assert re.fullmatch("[0-9a-f]{40}", commit) and path
        assert item["sha256"][entry["file"]] == entry["sha256"]
    simple = next(e for e in table["files"] if e["file"] == "SimpleSkin.gltf")
    assert source_url(simple) == (
        "https://raw.githubusercontent.com/KhronosGroup/glTF-Sample-Models/"
        "b0b14c8f1b3bce365a2e13e4451870004e139aec/2.0/SimpleSkin/glTF-Embedded/SimpleSkin.gltf"
    )


def test_an_extra_file_must_be_named_in_its_source_path():
    item = {
        "file": "A/A.gltf",
        "extra_files": ["A/A0.bin"],
        "source_path": "models/A.gltf (+A0.bin)",
    }
    assert load_tool("real_rigs_table").source_paths(item) == {
        "A/A.gltf": "models/A.gltf",
        "A/A0.bin": "models/A0.bin",
    }
    with pytest.raises(ValueError, match=r"A/B0\.bin is not named"):
        load_tool("real_rigs_table").source_paths({**item, "extra_files": ["A/B0.bin"]})


# ---------------------------------------------------------------------- a loopback server
class Server:
    """``http.server`` in a thread serving ``root``; ``requests`` lists the paths asked for."""

    def __init__(self, root):
        self.root, self.requests = root, []
        requests = self.requests

        class Handler(http.server.SimpleHTTPRequestHandler):
            def do_GET(self):
                requests.append(self.path)
                super().do_GET()

            def log_message(self, *args):
                pass

        handler = functools.partial(Handler, directory=str(root))
        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.thread = threading.Thread(
            target=self.httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True
        )
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def serve():
    servers = []

    def start(root):
        servers.append(Server(root))
        return servers[-1]

    yield start
    for s in servers:
        s.close()


CONTENT = {
    "One.glb": b"glTF one " * 500,
    "Two/Two.gltf": b'{"buffers": [{"uri": "Two0.bin"}]}\r\n',
    "Two/Two0.bin": bytes(range(256)) * 40,
}


def manifest_item(file, extra, source_path, **more):
    names = [file, *extra]
    return {
        "file": file,
        "extra_files": extra,
        "license": "CC-BY-4.0" if extra else "CC0-1.0",
        "attribution": "(c) 2017 Somebody" if extra else None,
        "source_repo": "someone/models",
        "source_path": source_path,
        "source_commit": "0123456789abcdef0123456789abcdef01234567",
        **more,
        "sha256": {n: hashlib.sha256(CONTENT[n]).hexdigest() for n in names},
        "bytes": {n: len(CONTENT[n]) for n in names},
    }


@pytest.fixture
def small(tmp_path, serve):
    """A table of three made-up files (the tool's format), their server, a destination."""
    manifest = {
        "description": "made up for the test",
        "items": [
            manifest_item("One.glb", [], "assets/one.glb"),
            manifest_item(
                "Two/Two.gltf",
                ["Two/Two0.bin"],
                "deep/two/Two.gltf (+Two0.bin)",
                obtained="rebuilt from text",
            ),
        ],
    }
    table = load_tool("real_rigs_table").table(manifest)
    site = tmp_path / "site"
    for entry in table["files"]:
        path = site / entry["source"]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(CONTENT[entry["file"]])
    server = serve(site)

    class Small:
        pass

    small = Small()
    small.table, small.site, small.server, small.dest = table, site, server, tmp_path / "dest"
    small.served = {e["file"]: site / e["source"] for e in table["files"]}
    return small


def fetch(small, **kwargs):
    return fetch_real_rigs(
        small.dest, small.server.url, progress=False, table=small.table, **kwargs
    )


def files_in(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def test_fetch_downloads_every_file_and_writes_the_licences(small):
    status = fetch(small)
    assert status == dict.fromkeys(CONTENT, "fetched")
    for name, data in CONTENT.items():
        assert (small.dest / name).read_bytes() == data
    assert files_in(small.dest) == sorted([*CONTENT, "LICENSES.md", "manifest.json"])
    assert json.loads((small.dest / "manifest.json").read_text()) == small.table["manifest"]
    licences = (small.dest / "LICENSES.md").read_text()
    assert "| `One.glb` | CC0-1.0 | none |" in licences
    assert "| `Two/Two0.bin` | CC-BY-4.0 | (c) 2017 Somebody |" in licences
    assert "`Two/Two.gltf`: the project's shared copy was rebuilt from text" in licences
    for entry in small.table["files"]:
        assert f"{entry['sha256']}  {entry['file']}" in licences
    assert sorted(small.server.requests) == sorted(f"/{e['source']}" for e in small.table["files"])


def test_fetch_skips_files_already_there_and_replaces_damaged_ones(small):
    fetch(small)
    small.server.requests.clear()
    assert fetch(small) == dict.fromkeys(CONTENT, "present")
    assert small.server.requests == []

    (small.dest / "One.glb").unlink()
    (small.dest / "Two/Two0.bin").write_bytes(b"damaged")
    status = fetch(small)
    assert status == {"One.glb": "fetched", "Two/Two.gltf": "present", "Two/Two0.bin": "fetched"}
    assert len(small.server.requests) == 2
    assert (small.dest / "Two/Two0.bin").read_bytes() == CONTENT["Two/Two0.bin"]


@pytest.mark.parametrize(
    "served, found",
    [
        (bytes([1]) + CONTENT["Two/Two0.bin"][1:], "sha256 "),  # same size, one byte differs
        (CONTENT["Two/Two0.bin"] + b"more", "more than the expected 10240 bytes"),
    ],
    ids=["one-byte", "too-long"],
)
def test_a_corrupted_download_is_refused_and_leaves_no_file(small, served, found):
    small.served["Two/Two0.bin"].write_bytes(served)
    (small.dest / "Two").mkdir(parents=True)
    (small.dest / "Two/Two0.bin").write_bytes(b"an old damaged copy")
    with pytest.raises(ChecksumError) as err:
        fetch(small)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"refused Two/Two0.bin from {small.server.url}/someone/models/")
    assert found in message and "nothing was kept" in message
    assert "never compared with a download" in message  # its item was rebuilt, not copied
    # the files before it are kept, verified; no trace of it, no manifest (not complete)
    assert files_in(small.dest) == ["One.glb", "Two/Two.gltf"]


def test_a_plain_copy_refused_does_not_mention_a_rebuild(small):
    small.served["One.glb"].write_bytes(b"x" * len(CONTENT["One.glb"]))
    with pytest.raises(ChecksumError, match=r"refused One\.glb") as err:
        fetch(small)
    assert "never compared" not in str(err.value)
    assert files_in(small.dest) == []


def test_an_unreachable_server_is_one_line(small):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(DownloadError) as err:
        fetch_real_rigs(small.dest, f"http://127.0.0.1:{port}", progress=False, table=small.table)
    message = str(err.value)
    assert message.startswith(f"could not reach http://127.0.0.1:{port}/someone/models/")
    assert "\n" not in message
    assert files_in(small.dest) == []


def test_a_silent_server_times_out_in_one_line(small):
    with socket.socket() as s:  # accepts connections (backlog), never answers
        s.bind(("127.0.0.1", 0))
        s.listen(4)
        url = f"http://127.0.0.1:{s.getsockname()[1]}"
        with pytest.raises(DownloadError, match=r"^no answer from .* within 0.2 s$"):
            fetch_real_rigs(small.dest, url, timeout=0.2, progress=False, table=small.table)
    assert files_in(small.dest) == []


def test_a_file_missing_on_the_server_is_an_http_error(small):
    small.served["Two/Two.gltf"].unlink()
    with pytest.raises(DownloadError, match=r"^could not download .*/Two.gltf: HTTP 404 "):
        fetch(small)
    assert files_in(small.dest) == ["One.glb"]


# ---------------------------------------------------------------------- where they are found
@pytest.fixture
def no_shared(tmp_path, monkeypatch):
    monkeypatch.setenv("AUTOCONNECT_SHARED", str(tmp_path / "no-shared-folder"))


def test_real_rigs_dir_finds_a_complete_fetch(small, no_shared, monkeypatch):
    monkeypatch.setenv("AUTOCONNECT_REAL_RIGS", str(small.dest))
    assert real_rigs_cache_dir() == small.dest
    assert real_rigs_dir() is None  # nothing fetched yet
    small.served["Two/Two0.bin"].write_bytes(b"wrong")
    with pytest.raises(ChecksumError):
        fetch(small)
    assert real_rigs_dir() is None  # a refused fetch is not complete
    small.served["Two/Two0.bin"].write_bytes(CONTENT["Two/Two0.bin"])
    fetch(small)
    assert real_rigs_dir() == small.dest
    (small.dest / "Two/Two0.bin").unlink()
    assert real_rigs_dir() is None  # a file it lists is gone


def test_the_shared_folder_comes_before_the_fetched_one(small, tmp_path, monkeypatch):
    fetch(small)
    monkeypatch.setenv("AUTOCONNECT_REAL_RIGS", str(small.dest))
    (tmp_path / "shared" / "real_rigs").mkdir(parents=True)
    monkeypatch.setenv("AUTOCONNECT_SHARED", str(tmp_path / "shared"))
    assert real_rigs_dir() == tmp_path / "shared" / "real_rigs"


def test_the_default_cache_is_under_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.delenv("AUTOCONNECT_REAL_RIGS", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert real_rigs_cache_dir() == tmp_path / "xdg" / "autoconnect-lite" / "real_rigs"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert real_rigs_cache_dir() == tmp_path / "home" / ".cache" / "autoconnect-lite" / "real_rigs"


# ---------------------------------------------------------------------- the command
@pytest.fixture
def small_cli(small, tmp_path, monkeypatch):
    """The command with the made-up table in place of the library's."""
    path = tmp_path / "table.json"
    path.write_text(json.dumps(small.table))
    monkeypatch.setattr(real_rigs, "TABLE", path)
    small.argv = ["fetch-real-rigs", "--dest", str(small.dest), "--no-progress"]
    small.argv += ["--base-url", small.server.url]
    return small


def test_cli_fetches_then_skips(small_cli, capsys):
    assert main(small_cli.argv) == 0
    out = capsys.readouterr().out
    assert "fetched  Two/Two0.bin" in out
    assert f"3 fetched, 0 already present, all checked, in {small_cli.dest}" in out
    assert main(small_cli.argv) == 0
    out = capsys.readouterr().out
    assert "present  One.glb" in out and "0 fetched, 3 already present" in out


def test_cli_refuses_a_corrupted_file_in_one_line(small_cli, capsys):
    small_cli.served["One.glb"].write_bytes(b"corrupted")
    assert main(small_cli.argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("autoconnect-lite fetch-real-rigs: error: refused One.glb from ")
    assert err.count("\n") == 1
    assert not (small_cli.dest / "One.glb").exists()


def test_cli_reports_an_unreachable_server_in_one_line(small_cli, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    argv = [*small_cli.argv[:-1], f"http://127.0.0.1:{port}"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("autoconnect-lite fetch-real-rigs: error: could not reach ")
    assert err.count("\n") == 1


def test_cli_refuses_a_timeout_that_is_not_positive(small_cli, capsys):
    assert main([*small_cli.argv, "--timeout", "0"]) == 2
    assert "--timeout must be positive, got 0" in capsys.readouterr().err
    assert not small_cli.dest.exists()


@pytest.mark.real_rigs
def test_cli_fetches_the_real_rigs_and_they_load(
    shared_rigs, tmp_path, serve, no_shared, monkeypatch, capsys
):
    """The library's own table, end to end: a mirror of the shared files laid out as on
    raw.githubusercontent.com, fetched, found by ``real_rigs_dir`` and loaded."""
    site = tmp_path / "site"
    for entry in load_table()["files"]:
        path = site / entry["source"]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes((shared_rigs / entry["file"]).read_bytes())
    server = serve(site)
    dest = tmp_path / "real_rigs"
    argv = ["fetch-real-rigs", "--dest", str(dest), "--base-url", server.url, "--no-progress"]
    assert main(argv) == 0
    assert "7 fetched, 0 already present" in capsys.readouterr().out
    assert (dest / "manifest.json").read_text() == (shared_rigs / "manifest.json").read_text()
    licences = (dest / "LICENSES.md").read_text()
    assert "CC-BY-4.0" in licences and "(c) 2017 Cesium" in licences
    monkeypatch.setenv("AUTOCONNECT_REAL_RIGS", str(dest))
    assert real_rigs_dir() == dest
    figure = load_character(dest / "RiggedFigure" / "RiggedFigure.gltf")  # finds its .bin
    assert figure.skeleton.n_joints == 19
