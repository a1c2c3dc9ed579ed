"""Commands that belong to no single subpackage."""
