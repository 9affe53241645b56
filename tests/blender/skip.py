#!/usr/bin/python3
"""Stands in for Blender when it is not installed: reports the test as skipped (77)."""
import sys
print("skipped: blender is not installed (harness/install-deps installs it)")
sys.exit(77)
