"""Example scenario files (TOML), installed as ``switchpot.scenarios`` package data.

Run one by name (``switchpot run two_rooms``), list them (``switchpot examples``) or copy them
for editing (``switchpot examples --copy DIR``); see :mod:`switchpot.examples`.
"""
