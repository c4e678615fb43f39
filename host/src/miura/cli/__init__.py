"""Thin argparse front ends. Every module ``*_cmd.py`` here that defines ``register(subparsers)``
is discovered by ``miura.cli.main``; see that module for the contract."""
