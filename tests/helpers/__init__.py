"""What more than one test module uses: small models, scenarios, synthetic results, probes.

A test module imports from here (``from helpers.cli import SHORT``), never from another test
module (``tests/test_architecture.py`` checks it); fixtures shared by several modules are in
``tests/conftest.py``.
"""
