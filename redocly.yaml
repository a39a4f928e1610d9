# Lint rules for openapi.yaml (tests/integration/openapi.cmake): every warning is an error.
extends:
  - recommended-strict
