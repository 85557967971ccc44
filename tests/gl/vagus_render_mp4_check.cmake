# Runs vagus-render to an MP4 (2 s at 10 fps, 64x64) and checks with ffprobe that the video
# has 20 frames of 64x64 and that its sidecar says the same.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${RENDER} -q --character builtin --duration 2 --fps 10 --size 64x64
                        --au 12=1 -o ${OUT}/video.mp4 RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/video.mp4)
  message(FATAL_ERROR "vagus-render did not write the video (${rc})")
endif()
execute_process(COMMAND ${FFPROBE} -v error -select_streams v:0 -count_frames
                        -show_entries stream=nb_read_frames,width,height,codec_name
                        -of default=noprint_wrappers=1 ${OUT}/video.mp4
                OUTPUT_VARIABLE probe RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ffprobe failed (${rc})")
endif()
foreach(expect "codec_name=h264" "width=64" "height=64" "nb_read_frames=20")
  string(FIND "${probe}" "${expect}" at)
  if(at LESS 0)
    message(FATAL_ERROR "expected ${expect}, ffprobe says:\n${probe}")
  endif()
endforeach()
file(READ ${OUT}/video.json sidecar)
string(JSON frames GET "${sidecar}" image frames)
string(JSON rate GET "${sidecar}" image frameRate)
string(JSON entries LENGTH "${sidecar}" timeline)
if(NOT frames EQUAL 20 OR NOT rate EQUAL 10 OR NOT entries EQUAL 20)
  message(FATAL_ERROR "unexpected video sidecar: frames ${frames}, rate ${rate}, timeline ${entries}")
endif()
