"""blastfsi's conformance checks for both components, through the helper installed with blastfsi:
one import, one test. ``plugin=`` registers this package when it runs from a source checkout;
when it is pip-installed its entry point is found instead."""

from blastfsi.core.testing import parametrize_with_checks


@parametrize_with_checks([("solid", "rigid"), ("gas", "stiffened")], plugin="blastfsi_rigid.plugin")
def test_blastfsi_conformance(check):
    check()
