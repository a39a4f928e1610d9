# src/server: archsimd (issue 4).
