"""Where models run: ``--device`` resolves to a device that is there, or stops with one line."""

from __future__ import annotations

import contextlib

import pytest
import torch

from autoconnect_lite.cli import main
from autoconnect_lite.runs.devices import (
    DeviceError,
    autocast,
    available_devices,
    distributed_backend,
    resolve_device,
)

NO_GPU = pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a CUDA GPU")


def test_cpu_is_always_there():
    assert resolve_device("cpu") == torch.device("cpu")
    assert resolve_device(torch.device("cpu")) == torch.device("cpu")
    assert available_devices()[0] == "cpu"


def test_auto_is_cuda_when_present_else_cpu():
    expected = torch.device("cuda", 0) if torch.cuda.is_available() else torch.device("cpu")
    assert resolve_device("auto") == expected
    assert resolve_device(None) == expected


@NO_GPU
@pytest.mark.parametrize("spec", ["cuda", "cuda:0", "CUDA:1"])
def test_a_missing_gpu_is_named_with_what_is_available(spec):
    with pytest.raises(DeviceError) as info:
        resolve_device(spec)
    message = str(info.value)
    assert spec.lower() in message and "available: cpu" in message
    assert "\n" not in message


def test_a_gpu_index_past_the_last_is_refused():
    n = torch.cuda.device_count() if torch.cuda.is_available() else 0
    with pytest.raises(DeviceError, match=f"device cuda:{n + 3} is not available"):
        resolve_device(f"cuda:{n + 3}")


@pytest.mark.skipif(torch.backends.mps.is_available(), reason="this machine has MPS")
def test_mps_without_metal_is_refused():
    with pytest.raises(DeviceError, match="device mps is not available"):
        resolve_device("mps")


@pytest.mark.parametrize("spec", ["gpu", "cuda:x", "tpu:0", ""])
def test_a_name_that_is_no_device_lists_the_accepted_forms(spec):
    with pytest.raises(DeviceError, match=r"unknown device .*auto, cpu, cuda, cuda:N, mps"):
        resolve_device(spec)


def test_bf16_autocast_only_on_cuda():
    assert isinstance(autocast(torch.device("cpu")), contextlib.nullcontext)
    assert distributed_backend(torch.device("cpu")) == "gloo"
    assert distributed_backend(torch.device("cuda", 0)) == "nccl"


#: Every command that runs a model, with the arguments it needs to get as far as the device.
MODEL_COMMANDS = {
    "train-rig": ["--preset", "tiny", "--out", "{tmp}/run"],
    "train-dpo": ["--out", "{tmp}/dpo"],
    "train-skin": ["--out", "{tmp}/skin"],
    "evaluate-rig": ["--count", "1"],
    "evaluate-skin": ["--count", "1"],
    "compare-rigs": ["--checkpoints", "{ckpt}", "--count", "1"],
    "rig": ["{mesh}", "-o", "{tmp}/out.glb"],
    "skin": ["{mesh}", "-o", "{tmp}/out.glb"],
}


@NO_GPU
@pytest.mark.parametrize("command", sorted(MODEL_COMMANDS))
def test_every_model_command_refuses_a_missing_device_in_one_line(
    command, tmp_path, capsys, tube_character
):
    from autoconnect_lite.paths import checkpoint_dir

    mesh = tmp_path / "tube.obj"
    tube_character.mesh.export(mesh)
    fill = {"tmp": str(tmp_path), "ckpt": str(checkpoint_dir("rigformer")), "mesh": str(mesh)}
    argv = [command, *(a.format(**fill) for a in MODEL_COMMANDS[command]), "--device", "cuda:1"]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert f"autoconnect-lite {command}: error: device cuda:1 is not available" in err[0]
    assert "Traceback" not in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before, "a refused run left files"
