"""``python -m mera``: the same as the ``mera`` command."""

from mera.cli import main

if __name__ == "__main__":
    main()
