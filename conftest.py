"""Project-wide pytest options (declared here so that every test folder can read them)."""


def pytest_addoption(parser):
    parser.addoption("--fsw-framing", default="space-packet-space-data-link",
                     choices=("space-packet-space-data-link", "fprime"),
                     help="framing of the integration tests' ground link")
