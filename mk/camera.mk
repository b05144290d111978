# mk/camera.mk - camera capture (section 7) with hidapi (Debian: libhidapi-dev).
#   make camera-check   the header with SPIKERECON_WITH_HIDAPI as C99 and C++ (-Werror),
#                       examples/camera_capture linked with -lhidapi-hidraw, and a
#                       run of it without a device (must fail cleanly, status 2)
#                       and on a raw capture file (--file); its outputs under a file size
#                       limit (tests/camera_write_test.sh)
#   make camera-capture build/camera_capture only
HIDAPI_CFLAGS ?= -I/usr/include/hidapi
HIDAPI_LIBS   ?= -lhidapi-hidraw

.PHONY: camera-check camera-capture

# it writes through the tool's checked output files (examples/cli.c)
$(BUILD)/camera_capture: examples/camera_capture.c examples/cli.c examples/cli_image.c examples/cli.h $(HDR) $(BUILD)/stb_impl.o
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -Werror -DSPIKERECON_WITH_HIDAPI $(HIDAPI_CFLAGS) $(STB_INC) $< examples/cli.c examples/cli_image.c \
	  $(BUILD)/stb_impl.o -o $@ $(HIDAPI_LIBS) $(LDLIBS)

camera-capture: $(BUILD)/camera_capture

# A raw tagged capture (400x250, 16 tag bits = row number) with garbage in front,
# written by tests/camera_rawgen.c (no device needed).
$(BUILD)/camera_rawgen: tests/camera_rawgen.c
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -Werror $< -o $@

camera-check: $(BUILD)/camera_capture $(BUILD)/camera_rawgen
	$(CC) $(WARN) -Werror -DSPIKERECON_WITH_HIDAPI $(HIDAPI_CFLAGS) -c tests/compile_check.c -o $(BUILD)/cc_hid.o
	$(CC) $(WARN) -Werror -DSPIKERECON_WITH_HIDAPI -DSPIKERECON_STATIC -DSPKR_NO_STDIO $(HIDAPI_CFLAGS) \
	  -c tests/compile_check.c -o $(BUILD)/cc_hid_static.o
	$(CXX) -x c++ -std=c++11 -Wall -Wextra -pedantic -Werror -DSPIKERECON_WITH_HIDAPI $(HIDAPI_CFLAGS) \
	  -c tests/compile_check.c -o $(BUILD)/cc_hid_cpp.o
	@status=0; $(BUILD)/camera_capture 0000:0000 1 $(BUILD)/camera_none.dat || status=$$?; \
	  if [ $$status -ne 2 ]; then echo "camera_capture without a device: status $$status, want 2"; exit 1; fi
	$(BUILD)/camera_rawgen $(BUILD)/camera_raw.bin 5
	$(BUILD)/camera_capture --file $(BUILD)/camera_raw.bin 5 $(BUILD)/camera_out.dat
	@test "$$(wc -c < $(BUILD)/camera_out.dat)" -eq 62500 || { echo "camera_out.dat: want 5 frames of 12500 bytes"; exit 1; }
	@# live: the framer feeds the reconstructor; 60 polls, every 10th as a frame of a 400x250 gray video
	$(BUILD)/camera_rawgen $(BUILD)/camera_raw60.bin 60
	$(BUILD)/camera_capture --file $(BUILD)/camera_raw60.bin 60 - --live $(BUILD)/camera_live.y4m --every 10 --method mahtf --rate 0.6
	@test "$$(wc -c < $(BUILD)/camera_live.y4m)" -eq $$((40 + 6 * (6 + 100000))) || { echo "camera_live.y4m: want the header and 6 frames"; exit 1; }
	@head -n 1 $(BUILD)/camera_live.y4m | grep -q '^YUV4MPEG2 W400 H250 F25:1 Ip A1:1 Cmono$$' || { echo "camera_live.y4m: bad header"; exit 1; }
	$(BUILD)/camera_rawgen $(BUILD)/camera_raw300.bin 300
	$(BUILD)/camera_capture --file $(BUILD)/camera_raw300.bin 300 $(BUILD)/camera_300.dat --live $(BUILD)/camera_every100.y4m --rate 0.6
	@test "$$(wc -c < $(BUILD)/camera_every100.y4m)" -eq $$((40 + 3 * (6 + 100000))) || { echo "camera_every100.y4m: want the header and polls 0, 100, 200"; exit 1; }
	@test "$$(wc -c < $(BUILD)/camera_300.dat)" -eq 3750000 || { echo "camera_300.dat: want all 300 frames"; exit 1; }
	@rm -f $(BUILD)/camera_300.dat $(BUILD)/camera_every100.y4m
	@status=0; $(BUILD)/camera_capture --file $(BUILD)/camera_raw60.bin 61 - --live $(BUILD)/camera_short.y4m || status=$$?; \
	  if [ $$status -ne 2 ] || [ -e $(BUILD)/camera_short.y4m ] || ls -A $(BUILD) | grep -q '^\.spikerecon-.*\.tmp$$'; then \
	    echo "a short capture must fail (status $$status, want 2) and leave no video"; exit 1; fi
	sh tests/camera_write_test.sh $(BUILD)
	@echo "camera-check: ok"
