import pytest

from Localizer.synthetic import make_case


@pytest.fixture(scope="session")
def rocky_case():
    return make_case("rocky", 11)


@pytest.fixture(scope="session")
def plains_case():
    return make_case("plains", 12)
