# The two commands of the README: `make run` and `make test`. Each installs
# what is missing (Debian packages via apt-get), builds, and does its job.

CARGO ?= cargo

.PHONY: all deps build run test memcheck clean

all: build

deps:
	@scripts/deps.sh

build: deps
	$(CARGO) build --release --workspace

# The paper's default case (figure 3, R_d = 2): time integration (10 output
# times per decade for the space-time chart), the exact steady state, and the
# charts (profiles, spacetime, rhomboid as .svg and .png). Outputs in out/fig3-rd2/.
run: deps
	$(CARGO) run --release --bin granstokes -- run fig3-rd2 --set output.per_decade=10 --plot

test: deps
	$(CARGO) test --release --workspace
	scripts/memcheck.sh

memcheck: deps
	scripts/memcheck.sh

clean:
	$(CARGO) clean
