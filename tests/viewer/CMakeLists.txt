# Viewer test (label viewer): the live web viewer in front of the fake server, screenshotted
# with headless Chromium (tests/viewer/test_viewer.py, pytest).
if(NOT TARGET fake_server)
  return()
endif()
find_program(FLUIDRAY_CHROMIUM chromium)
add_test(NAME viewer.web
  COMMAND ${PROJECT_SOURCE_DIR}/.venv/bin/python -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_viewer.py)
set_tests_properties(viewer.web PROPERTIES LABELS "viewer;server" TIMEOUT 300
  ENVIRONMENT "FLUIDRAY_FAKE_SERVER=$<TARGET_FILE:fake_server>;FLUIDRAY_CHROMIUM=${FLUIDRAY_CHROMIUM};FLUIDRAY_VIEWER_OUT=${CMAKE_CURRENT_BINARY_DIR}")
