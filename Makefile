# The two commands of the README: `make run` and `make test`. Each installs
# what is missing (Debian packages via apt-get), builds, and does its job.

CARGO ?= cargo

.PHONY: all deps build run test memcheck bench bench-peers bench-scaling bench-sensitivity clean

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
	@scripts/deps.sh python3-venv
	$(CARGO) test --release --workspace
	# sundials-wrap built without its optimised kernels (the feature `kernels`).
	$(CARGO) test --release -p sundials-wrap --no-default-features
	scripts/memcheck.sh
	scripts/vectorised.sh
	scripts/python_test.sh

memcheck: deps
	scripts/memcheck.sh

# Speed (not part of `make test`; docs/performance.md). Outputs in bench/out/.
bench: deps
	$(CARGO) bench --bench solver

# granstokes against SciPy's solve_ivp (BDF, Radau, LSODA; in a local virtual
# environment), scikit-sundae's CVODE (SUNDIALS 7 from Python) and diffsol's
# BDF, TR-BDF2 and ESDIRK34, at the same error, on each of PEER_CASES with
# N = PEER_CELLS: a table per case (bench/out/peers/CASE/peers.txt) and the summary
# of each peer's fastest variant (bench/out/peers.txt).
VENV := bench/peers/.venv
PEER_CASES ?= fig3-rd2 fig2b-lithostatic fig4-phi0.5 fig8-base
PEER_CELLS ?= 200
PEER_TARGET ?= 1e-6
# SciPy's variants (scipy_peer.py --variants; `all` adds LSODA with a dense analytic Jacobian).
PEER_SCIPY_VARIANTS ?=
bench-peers:
	@scripts/deps.sh python3-venv
	$(CARGO) build --release --example peers
	$(CARGO) build --release --manifest-path bench/diffsol-peer/Cargo.toml
	test -x $(VENV)/bin/python || python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q -r bench/peers/requirements.txt
	set -e; for c in $(PEER_CASES); do \
	    d=bench/out/peers/$$c; \
	    target/release/examples/peers $$c $(PEER_CELLS) $$d $(PEER_TARGET); \
	    bench/diffsol-peer/target/release/diffsol-peer $$d; \
	    $(VENV)/bin/python bench/peers/scipy_peer.py $$d $(if $(PEER_SCIPY_VARIANTS),--variants $(PEER_SCIPY_VARIANTS)); \
	    $(VENV)/bin/python bench/peers/sundae_peer.py $$d; \
	    $(VENV)/bin/python bench/peers/table.py $$d | tee $$d/peers.txt; \
	done
	$(VENV)/bin/python bench/peers/table.py --summary $(addprefix bench/out/peers/,$(PEER_CASES)) | tee bench/out/peers.txt

# Wall time against N for band, KLU and dense: whole solves to N = 100 000 (dense to 400), the cost of
# 300 steps to N = 100 000, with the fitted exponents.
bench-scaling: deps
	mkdir -p bench/out
	$(CARGO) run --release --example scaling -- bench/out | tee bench/out/scaling.txt

# Sensitivities against plain runs and central differences, and a fit, in
# one process; then granstokes' sensitivities against diffsol's forward
# sensitivities on the same problem, in one process (docs/performance.md,
# "Sensitivities and fitting").
bench-sensitivity: deps
	mkdir -p bench/out
	$(CARGO) run --release --example sensitivity_bench -- fig3-rd2 5 | tee bench/out/sensitivity.txt
	$(CARGO) build --release --manifest-path bench/diffsol-peer/Cargo.toml
	bench/diffsol-peer/target/release/diffsol-sens fig3-rd2 5 | tee -a bench/out/sensitivity.txt

clean:
	$(CARGO) clean
