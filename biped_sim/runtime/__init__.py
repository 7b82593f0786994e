"""What a process runs with: the math libraries' CPU kernels (`cpu_kernels`)."""
