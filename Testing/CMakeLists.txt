# Integration tests (Python peers, end-to-end) are added here.
