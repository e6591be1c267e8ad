"""Plugins along an ``extends`` chain: each base's ``plugins`` are imported beside the file that
declares them, by the command and by a sweep's worker processes (fresh processes: a plugin's
registration must not outlive its test)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib

import pytest

from linmotor import sweeps
from linmotor.scenarios import ScenarioError, load_config

from helpers import cli_process, write
from stages import BASE


LAW = '''
from linmotor.control.pid import PIDFF
from linmotor.control.registry import preset

preset("{name}", PIDFF, "a user's PD ({name})", kp=20000.0, kd=60.0)
'''


def test_plugins_concatenate_each_found_beside_the_file_that_declares_it(tmp_path):
    write(tmp_path / "lab" / "law_of_the_base.py", LAW.format(name="BaseLaw"))
    write(tmp_path / "lab" / "base.toml", 'plugins = ["law_of_the_base"]\n' + BASE.replace(
        '[[controllers]]\nname = "PID"\n[[controllers]]\nname = "DCARC1"\n', '[[controllers]]\nname = "BaseLaw"\n'))
    write(tmp_path / "mine" / "law_of_the_child.py", LAW.format(name="ChildLaw"))
    # the base's plugins alone (the child has none), found beside the base, not beside the child
    f = write(tmp_path / "mine" / "a.toml", 'extends = "../lab/base.toml"\nname = "a"\n')
    rc, out, err = cli_process("validate", f, cwd=tmp_path)
    assert rc == 0 and "(BaseLaw)" in out, err
    rc, out, err = cli_process("show", f, cwd=tmp_path)
    assert rc == 0 and tomllib.loads(out)["plugins"] == ["law_of_the_base"], err
    # the child's list adds to the base's (the base's first, a repeated entry once)
    f = write(tmp_path / "mine" / "b.toml", 'extends = "../lab/base.toml"\nname = "b"\n'
              'plugins = ["law_of_the_child", "law_of_the_base"]\n'
              '[[controllers]]\nname = "BaseLaw"\n[[controllers]]\nname = "ChildLaw"\n')
    rc, out, err = cli_process("validate", f, cwd=tmp_path)
    assert rc == 0 and "(BaseLaw, ChildLaw)" in out, err
    rc, out, err = cli_process("show", f, cwd=tmp_path)
    assert tomllib.loads(out)["plugins"] == ["law_of_the_base", "law_of_the_child"], err
    # an entry that is not found names the file that declares it and where it was looked for
    write(tmp_path / "lab" / "base.toml", 'plugins = ["law_nowhere"]\n' + BASE)
    f = write(tmp_path / "mine" / "c.toml", 'extends = "../lab/base.toml"\nname = "c"\n')
    rc, out, err = cli_process("validate", f, cwd=tmp_path)
    assert rc == 2 and err.count("\n") == 1, err
    assert (f"plugins[0] (set in {f.parent}/../lab/base.toml, which {f} extends): 'law_nowhere' cannot be imported: "
            f"ModuleNotFoundError: No module named 'law_nowhere'; looked for beside {f.parent}/../lab/base.toml "
            f"({tmp_path / 'lab'}), then on the Python path") in err


def test_plugins_from_standard_input_are_looked_for_in_the_current_directory(tmp_path):
    write(tmp_path / "law_of_stdin.py", LAW.format(name="PipedLaw"))
    # -P: the current directory is not on the path as for the installed command (python -m would put it)
    p = subprocess.run([sys.executable, "-P", "-m", "linmotor", "validate", "-"], capture_output=True, text=True,
                       input='plugins = ["law_of_stdin"]\nextends = "demo"\nname = "piped"\n'
                       '[[controllers]]\nname = "PipedLaw"\n', cwd=tmp_path, timeout=120)
    assert p.returncode == 0 and "(PipedLaw)" in p.stdout, p.stderr


@pytest.mark.slow
def test_a_sweep_s_workers_find_the_plugins_of_the_base_s_base(tmp_path):
    write(tmp_path / "lab" / "law_of_the_base.py", LAW.format(name="BaseLaw"))
    write(tmp_path / "lab" / "base.toml", 'plugins = ["law_of_the_base"]\n' + BASE.replace(
        '[[controllers]]\nname = "PID"\n[[controllers]]\nname = "DCARC1"\n', '[[controllers]]\nname = "BaseLaw"\n'))
    write(tmp_path / "mine" / "a.toml", 'extends = "../lab/base.toml"\nname = "a"\nduration = 0.05\n')
    f = write(tmp_path / "mine" / "sw.toml", 'base = "a.toml"\ncontrollers = ["BaseLaw"]\n[[vary]]\n'
              'path = "controllers[BaseLaw].params.kp"\nvalues = [10000.0, 20000.0]\n')
    assert sweeps.plugin_dir(str(tmp_path / "mine" / "a.toml")).split(os.pathsep) == \
        [str(tmp_path / "mine"), str(tmp_path / "lab")]
    rc, out, err = cli_process("sweep", f, "--workers", "2", "--store", tmp_path / "s.sqlite", "--json", "-", cwd=tmp_path)
    assert rc == 0 and [r["status"] for r in json.loads(out)] == ["ok", "ok"], err


def test_a_bad_plugins_entry_of_a_base_names_the_base(tmp_path):
    write(tmp_path / "base.toml", 'plugins = ["../lab/my_law", 3]\n' + BASE)
    f = write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\nplugins = ["json"]\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    assert str(e.value) == (f"{f}: plugins[0] (set in {tmp_path / 'base.toml'}, which {f} extends): is not a module "
                            "name; accepted is a module name such as my_law or lab.controllers (the file my_law.py "
                            "beside the scenario, not a path); got '../lab/my_law' (and 1 more: plugins[1])")
