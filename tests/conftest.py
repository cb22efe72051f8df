import pytest


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu():
    """The one place the test suite starts Taichi: CPU backend, f64."""
    import cbpd_taichi

    cbpd_taichi.init("cpu", "f64")
    yield
