# The standalone C example: gear4 + the generated RK4, no Python, no CasADi.
#   make            build ./gear4_rk4
#   make run        write gear4_rk4.csv (20 s of simulated time from rest, Table 1)
#   make clean      (the build outputs are ignored by git: examples/.gitignore)
CC = cc
CFLAGS = -std=c99 -O2 -Wall -Wextra -pedantic
GEN = ../generated

gear4_rk4: gear4_rk4.c $(GEN)/gear4.c $(GEN)/gear4.h
	$(CC) $(CFLAGS) -I$(GEN) gear4_rk4.c $(GEN)/gear4.c -lm -o $@

run: gear4_rk4
	./gear4_rk4 > gear4_rk4.csv

clean:
	rm -f gear4_rk4 gear4_rk4.csv

.PHONY: run clean
