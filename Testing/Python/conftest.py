"""Shared fixtures: the nirtrack binary, a scratch folder, the shipped resources."""
import os
import pathlib
import shutil
import subprocess

import pytest


@pytest.fixture(scope="session")
def nirtrack() -> str:
    path = os.environ.get("NIRTRACK")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("NIRTRACK must point at the nirtrack binary (set by CTest)")
    return path


@pytest.fixture(scope="session")
def resources() -> pathlib.Path:
    return pathlib.Path(os.environ.get("NIR_RESOURCES", pathlib.Path(__file__).parents[2] / "Resources"))


@pytest.fixture()
def scratch(tmp_path_factory, request) -> pathlib.Path:
    base = os.environ.get("NIR_TEST_TMP")
    if base:
        # Fresh on every run: a test that refuses to overwrite its own earlier output must not fail
        # on a rerun.
        folder = pathlib.Path(base) / request.node.name
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        return folder
    return tmp_path_factory.mktemp(request.node.name)


def sanitized() -> bool:
    """nirtrack is the AddressSanitizer build (scripts/test-hardening.sh): several times slower, and its
    resident memory holds ASan's quarantine, so speed and memory bounds do not apply."""
    return "ASAN_OPTIONS" in os.environ


def run(nirtrack: str, *args: str, timeout: float = 120, check: bool = False) -> subprocess.CompletedProcess:
    result = subprocess.run([nirtrack, *map(str, args)], capture_output=True, text=True, timeout=timeout)
    if check and result.returncode != 0:
        raise AssertionError(f"nirtrack {' '.join(map(str, args))} failed ({result.returncode}): {result.stderr}")
    return result
