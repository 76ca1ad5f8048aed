"""Fixtures of the FMU tests."""
import pytest
from tests.helpers import REPO_ROOT




@pytest.fixture(scope="module")
def short_design(tmp_path_factory):
    """The seed design shortened to 4 spans: the FE FMU set up in a second or so."""
    p = tmp_path_factory.mktemp("designs") / "seed4.toml"
    text = (REPO_ROOT / "catenary_model" / "fe" / "designs" / "seed.toml").read_text()
    p.write_text(text.replace("spans = 30", "spans = 4"))
    return p
