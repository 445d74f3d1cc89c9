"""``python -m hsavctl``: the same application as the ``hsavctl`` script."""

from hsavctl.cli.main import app

if __name__ == "__main__":
    app(prog_name="hsavctl")
