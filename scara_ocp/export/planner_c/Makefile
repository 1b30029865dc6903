# Builds the @robot@ planner: `plan` (the example program) and lib@prefix@_planner.so.
# Written by scara_ocp's export-planner. IPOPT comes from the CasADi wheel found at export
# time; the rpath lets `plan` find it without LD_LIBRARY_PATH, and without Python.
CASADI_DIR = @casadi_dir@
CC ?= cc
CFLAGS ?= -O1
WARNINGS = -Wall -Wextra
CPPFLAGS += -I$(CASADI_DIR)/include
LDLIBS = -L$(CASADI_DIR) -lipopt -Wl,-rpath,$(CASADI_DIR) -lm

all: plan lib@prefix@_planner.so

# The CasADi-generated NLP: about 10 s to compile at -O1, whatever the number of intervals.
@prefix@_nlp.o: @prefix@_nlp.c @prefix@_nlp.h
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARNINGS) -fPIC -c $< -o $@

@prefix@_planner.o: @prefix@_planner.c @prefix@_planner.h @prefix@_planner_data.h @prefix@_nlp.h
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARNINGS) -fPIC -c $< -o $@

plan.o: plan.c @prefix@_planner.h
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARNINGS) -c $< -o $@

plan: plan.o @prefix@_planner.o @prefix@_nlp.o
	$(CC) $(CFLAGS) $^ -o $@ $(LDLIBS)

lib@prefix@_planner.so: @prefix@_planner.o @prefix@_nlp.o
	$(CC) -shared $(CFLAGS) $^ -o $@ $(LDLIBS)

clean:
	rm -f plan plan.o @prefix@_planner.o @prefix@_nlp.o lib@prefix@_planner.so

.PHONY: all clean
