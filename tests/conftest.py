"""Shared fixtures (helper functions are in :mod:`tests.helpers`)."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

from instances.instance import Instance
from tests.helpers import hand_instance


@pytest.fixture(autouse=True, scope="session")
def _private_dstar_cache(tmp_path_factory) -> Iterator[None]:
    """Tests never touch the user's d* cache (:mod:`instances.formats.cache`): one private cache per run.

    Subprocesses started by tests inherit it through the environment.
    """
    mp = pytest.MonkeyPatch()
    mp.setenv("EDVRP_CACHE_DIR", str(tmp_path_factory.mktemp("dstar-cache")))
    yield
    mp.undo()


@pytest.fixture(autouse=True)
def _no_leftover_interrupt() -> Iterator[None]:
    """A test that requests an interrupt (Ctrl-C) must not stop the solves of the next test."""
    yield
    from instances.stopping import clear_interrupt

    clear_interrupt()


@pytest.fixture
def hand() -> Instance:
    """The hand-computed two-line, two-machine instance (:func:`tests.helpers.hand_instance`)."""
    return hand_instance()


@pytest.fixture(scope="session")
def tiny_farm() -> Instance:
    """A generated 6-line, 2-machine farm: brute force and the MIP solve it in about a second."""
    from instances.generate.generator import generate_instance

    return generate_instance(lines=6, machines=2, seed=3)


@pytest.fixture
def cli(capsys) -> Callable[..., tuple[int, str, str]]:
    """``cli(*argv) -> (exit code, stdout, stderr)`` of ``edvrp`` (argparse's SystemExit becomes its code)."""
    from edvrp.cli import main

    def run(*argv) -> tuple[int, str, str]:
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture
def cli_fails(cli) -> Callable[..., str]:
    """``cli_fails(argv, pattern, written=None)``: exit 2, one stderr line holding ``pattern``,
    no traceback, and nothing written at ``written`` (nor its ``.tmp``). Returns the line."""
    def check(argv, pattern: str, written=None) -> str:
        code, out, err = cli(*argv)
        assert code == 2, (argv, out, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert "Traceback" not in err
        assert pattern in lines[0], lines[0]
        if written is not None:
            assert not written.exists()
            assert not written.with_name(written.name + ".tmp").exists()
        return lines[0]

    return check


@pytest.fixture(scope="session")
def geojson_examples() -> dict[str, Instance]:
    """The example GeoJSON farms (instances/data/examples), read with a 12 m swath."""
    from instances.formats.geojson_in import read_geojson
    from tests.helpers import EXAMPLE_NAMES, EXAMPLES

    return {n: read_geojson(EXAMPLES / f"{n}.geojson", 12.0) for n in EXAMPLE_NAMES}
