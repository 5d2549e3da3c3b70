"""The live viewer of a session, in the browser (``--viewer``)."""
