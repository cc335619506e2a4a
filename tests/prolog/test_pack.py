"""The repository as an SWI-Prolog pack (pack.pl): installed with pack_install/2 from a
checkout, `use_module(library(qbo_wire))` loads the protocol's client."""

import subprocess

from server.wire.decision_client import REPO


def _swipl(goal: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(["swipl", "-g", goal, "-t", "halt"], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


def test_the_checkout_installs_as_a_pack(tmp_path):
    packs = tmp_path / "packs"
    packs.mkdir()
    # link(true): the pack is the checkout (a copy would take .venv and .git along)
    installed = _swipl(f"pack_install('file://{REPO}', [interactive(false), link(true), "
                       f"package_directory('{packs}')])", tmp_path)
    assert installed.returncode == 0, installed.stdout + installed.stderr
    assert (packs / "qbo_prolog" / "pack.pl").is_file(), sorted(p.name for p in packs.iterdir())
    used = _swipl(f"attach_packs('{packs}'), use_module(library(qbo_wire)), "
                  "qbo_error_message(error(qbo_protocol(look_cut_short), _), M), "
                  "format('~w~n', [M]), "
                  "module_property(qbo_wire, file(F)), format('~w~n', [F])", tmp_path)
    assert used.returncode == 0, used.stdout + used.stderr
    message, loaded = used.stdout.splitlines()[-2:]
    assert message.startswith("looking_Qbo answer cut short"), used.stdout
    assert loaded.endswith("prolog/qbo_wire.pl"), used.stdout
