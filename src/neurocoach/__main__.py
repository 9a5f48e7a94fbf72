"""``python -m neurocoach``: the same as the ``neurocoach`` command."""

from neurocoach.cli import main

if __name__ == "__main__":
    main()
