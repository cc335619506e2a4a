"""Not the simulator: what every package needs of the machine it runs on.

Records written whole (files.py), a child that ends with its parent (lifetime.py), a
stop on SIGINT or SIGTERM that never cuts a record in half (stopping.py), PyBullet's C
output kept off the terminal (quiet.py), fd 1 copied into a log (tee.py), closed standard
streams opened on /dev/null (streams.py), one core per run (cores.py), the machine a result
was measured on (machine.py).  The group sits
inside sim/ because sim/ is the bottom of the import order (tests/test_architecture.py):
server/ and classifier/ may import it, and it imports nothing of the project.
"""
