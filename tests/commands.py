"""Running the ``tsmc`` command in-process, for the tests of its subcommands."""

from __future__ import annotations

from tsmc.cli import main


def cli(argv, capsys):
    """Run ``tsmc argv`` in-process: (exit status, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse errors, --help and --version exit
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err
