"""Small shared helpers (seeding, provenance)."""
