"""The project's own tooling, not the product: the documentation's generator (docs/)."""
