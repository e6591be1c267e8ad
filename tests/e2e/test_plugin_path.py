"""A scenario's plugin directory is on the import path for the plugin's import only."""

from __future__ import annotations

import sys

import pytest

from linmotor.control import registry

PLUGIN = '''
import helper_of_the_law  # a sibling module, imported while the plugin is imported
from linmotor.control.pid import PIDFF
from linmotor.control.registry import preset

preset("{name}", PIDFF, "a user's PD", kp=helper_of_the_law.KP, kd=50.0)
'''


@pytest.fixture(autouse=True)
def _leave_no_trace(monkeypatch):
    """The registry, sys.path and sys.modules as they were: other tests list every preset."""
    registry.presets()  # the built-ins registered before the copy
    monkeypatch.setattr(registry, "_PRESETS", dict(registry._PRESETS))
    monkeypatch.setattr(sys, "path", list(sys.path))
    yield
    for m in ("law_path_a", "law_path_b", "law_path_c", "helper_of_the_law"):
        sys.modules.pop(m, None)


def test_load_plugin_restores_sys_path(tmp_path):
    (tmp_path / "law_path_a.py").write_text(PLUGIN.format(name="PathA"))
    (tmp_path / "helper_of_the_law.py").write_text("KP = 12345.0\n")
    before = list(sys.path)
    registry.load_plugin("law_path_a", str(tmp_path))
    assert sys.path == before and str(tmp_path) not in sys.path
    assert registry.make("PathA").kp == 12345.0
    (tmp_path / "law_path_b.py").write_text("raise RuntimeError('broken')\n")
    with pytest.raises(ValueError, match=r"'law_path_b' cannot be imported: RuntimeError: broken"):
        registry.load_plugin("law_path_b", str(tmp_path))
    assert sys.path == before  # after a failed import too


def test_a_directory_already_on_the_path_stays(tmp_path):
    sys.path.insert(0, str(tmp_path))
    (tmp_path / "law_path_c.py").write_text("X = 1\n")
    registry.load_plugin("law_path_c", str(tmp_path))
    assert sys.path[0] == str(tmp_path)
