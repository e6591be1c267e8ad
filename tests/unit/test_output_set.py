"""An output directory written as one set keeps everything linmotor did not write: hidden files,
empty directories, symbolic links, with their mode and times; outputs of an earlier set that the
new set does not repeat are not carried."""

from __future__ import annotations

import os
import stat

from linmotor.files import OutputSet


def publish(d, names):
    with OutputSet(d) as s:
        for n in names:
            (s.path / n).parent.mkdir(parents=True, exist_ok=True)
            (s.path / n).write_text(n)
        s.publish()


def test_the_users_files_survive_a_new_set_with_their_mode_and_times(tmp_path):
    d = tmp_path / "o"
    publish(d, ["a.json", "sub/b.png"])
    (d / ".gitignore").write_text("*.npz\n")
    (d / "notes").mkdir()
    (d / "notes" / ".keep").write_text("")
    (d / "sub" / "mine.txt").write_text("mine")
    (d / "priv").mkdir()
    (d / "priv" / "data").write_text("x")
    os.chmod(d / "priv", 0o700)
    os.utime(d / "priv" / "data", (1.5e9, 1.5e9))
    os.utime(d / "priv", (1.5e9, 1.5e9))
    (d / "link").symlink_to(tmp_path)
    ino = (d / "priv" / "data").stat().st_ino
    publish(d, ["c.json"])
    assert (d / ".gitignore").read_text() == "*.npz\n" and (d / "notes" / ".keep").is_file()
    assert (d / "sub" / "mine.txt").read_text() == "mine" and not (d / "sub" / "b.png").exists()
    assert not (d / "a.json").exists() and (d / "c.json").read_text() == "c.json"
    assert stat.S_IMODE((d / "priv").stat().st_mode) == 0o700 and (d / "priv").stat().st_mtime == 1.5e9
    assert (d / "priv" / "data").stat().st_ino == ino and (d / "priv" / "data").stat().st_mtime == 1.5e9
    assert (d / "link").is_symlink() and os.readlink(d / "link") == str(tmp_path)


def test_a_directory_that_held_only_an_earlier_sets_files_is_not_carried(tmp_path):
    d = tmp_path / "o"
    publish(d, ["dcarc/a.png", "metrics.json"])
    publish(d, ["padob/b.png", "metrics.json"])
    assert sorted(p.name for p in d.iterdir() if not p.name.startswith(".")) == ["metrics.json", "padob"]
