# The two commands of the README: `make run` and `make test`. Each installs
# what is missing (Debian packages via apt-get), builds, and does its job.

CARGO ?= cargo

.PHONY: all deps build run test memcheck clean

all: build

deps:
	@scripts/deps.sh

build: deps
	$(CARGO) build --release --workspace

run: deps
	$(CARGO) run --release -p sundials-wrap --example heat

test: deps
	$(CARGO) test --workspace
	scripts/memcheck.sh

memcheck: deps
	scripts/memcheck.sh

clean:
	$(CARGO) clean
