"""blastfsi tools: the command line, comparative studies and plotting, above the core.

Tools import the core's contracts and the public API; the core never imports a tool
(tests/test_architecture.py checks the import graph).
"""
