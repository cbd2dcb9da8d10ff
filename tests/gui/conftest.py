"""Fixtures for the console browser tests (the shared `browser` fixture is in tests/conftest.py)."""

import pytest


@pytest.fixture
def page(browser):
    pg = browser.new_page()
    yield pg
    pg.close()
