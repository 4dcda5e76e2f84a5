"""Master algorithms: fixed-step Jacobi and Gauss-Seidel, iterative coupling, adaptive steps, events and exact time."""
