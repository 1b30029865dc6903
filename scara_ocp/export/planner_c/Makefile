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

OBJECTS = @prefix@_planner.o @prefix@_nlp.o @prefix@_smooth_nlp.o@cycle_objects@

# The CasADi-generated NLPs (stage 1 and the smoothing stage, and a whole cycle's two
# when exported with --stops): about 10 s each to compile
# at -O1, whatever the number of intervals (make -j2 builds them side by side).
@prefix@_nlp.o: @prefix@_nlp.c @prefix@_nlp.h
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARNINGS) -fPIC -c $< -o $@

@prefix@_smooth_nlp.o: @prefix@_smooth_nlp.c @prefix@_smooth_nlp.h
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARNINGS) -fPIC -c $< -o $@

@cycle_rules@@prefix@_planner.o: @prefix@_planner.c @prefix@_planner.h @prefix@_planner_data.h @prefix@_nlp.h @prefix@_smooth_nlp.h@cycle_headers@
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARNINGS) -fPIC -c $< -o $@

plan.o: plan.c @prefix@_planner.h
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARNINGS) -c $< -o $@

plan: plan.o $(OBJECTS)
	$(CC) $(CFLAGS) $^ -o $@ $(LDLIBS)

lib@prefix@_planner.so: $(OBJECTS)
	$(CC) -shared $(CFLAGS) $^ -o $@ $(LDLIBS)

clean:
	rm -f plan plan.o $(OBJECTS) lib@prefix@_planner.so

.PHONY: all clean
