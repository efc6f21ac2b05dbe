"""The bot tests run a live server on a fresh database per backend, like the HTTP tests."""

from tests.api.conftest import fresh_db_url

__all__ = ["fresh_db_url"]
