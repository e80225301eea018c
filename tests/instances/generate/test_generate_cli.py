"""``edvrp generate --size large --fields N``: the generator's large farms from the command line."""

from __future__ import annotations

import numpy as np

from instances.formats.io import load_instance
from instances.generate.generator import generate_instance


def test_generate_size_large_writes_the_generators_farm(cli, tmp_path):
    out = tmp_path / "big.json"
    code, stdout, err = cli("generate", "--size", "large", "--fields", 7, "--machines", 3, "--seed", 3, "-o", out)
    assert code == 0, err
    inst = load_instance(out)
    ref = generate_instance(fields=7, machines=3, seed=3, size="large")
    assert inst.farm.n_fields == 7 and inst.n_lines == ref.n_lines and inst.name == "farm-fL7-m3-s3"
    assert np.array_equal(inst.distance, ref.distance) and inst.machines == ref.machines
    assert inst.meta["generator"]["size"] == "large"
    assert stdout.startswith(f"wrote {out}: {ref.n_lines} lines + depot")


def test_generate_fields_are_checked_per_size(cli_fails, tmp_path):
    out = tmp_path / "f.json"
    cli_fails(["generate", "--fields", 5, "-o", out], "argument --fields: 5 is not one of 1, 2, 3, 4, 6", written=out)
    cli_fails(["generate", "--size", "large", "--fields", 81, "-o", out], "argument --fields: 81 is not 1 to 80",
              written=out)
    cli_fails(["generate", "--size", "large", "--fields", 0, "-o", out], "--fields", written=out)
    cli_fails(["generate", "--size", "huge", "-o", out], "argument --size: invalid choice: 'huge'", written=out)
