"""Lint with the ament_flake8 settings (max line 99), through plain pytest."""

import subprocess
import sys

from conftest import ROOT


def test_flake8():
    done = subprocess.run(
        [sys.executable, '-m', 'flake8', '--max-line-length', '99', '--extend-ignore', 'E203',
         'cdpr_fk_ros', 'test', 'setup.py'], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
