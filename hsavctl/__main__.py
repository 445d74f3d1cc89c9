from hsavctl.cli.main import app

app()
