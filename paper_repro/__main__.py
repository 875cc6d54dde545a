"""``python -m paper_repro``: run the kit's command line (see ``paper_repro.cli``)."""

from paper_repro.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
