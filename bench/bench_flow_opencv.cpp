// bench_flow_opencv.cpp - OpenCV side of bench/bench_flow.c (compiled only when
// pkg-config finds opencv4): DIS (ultrafast / fast / medium presets) and
// Farneback on the same float frames, one thread. Same flow convention as
// spikerecon: I1(x + flow(x)) ~ I0(x).
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>
#include <cstring>

static cv::Mat to8u(const float *img, int w, int h) {
    cv::Mat f(h, w, CV_32F, const_cast<float *>(img)), out;
    f.convertTo(out, CV_8U); // saturating round to 0..255
    return out;
}

extern "C" void bench_cv_init(void) { cv::setNumThreads(1); }

// method: 0 DIS ultrafast, 1 DIS fast, 2 DIS medium, 3 Farneback. Returns 0 on success.
extern "C" int bench_cv_flow(int method, const float *a, const float *b, int w, int h, float *u, float *v) {
    try {
        cv::Mat i0 = to8u(a, w, h), i1 = to8u(b, w, h), flow;
        if (method <= 2) {
            static const int presets[3] = {cv::DISOpticalFlow::PRESET_ULTRAFAST, cv::DISOpticalFlow::PRESET_FAST,
                                           cv::DISOpticalFlow::PRESET_MEDIUM};
            cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(presets[method]);
            dis->calc(i0, i1, flow);
        } else {
            cv::calcOpticalFlowFarneback(i0, i1, flow, 0.5, 4, 15, 5, 7, 1.5, 0);
        }
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                cv::Point2f p = flow.at<cv::Point2f>(y, x);
                u[(size_t)y * w + x] = p.x;
                v[(size_t)y * w + x] = p.y;
            }
        return 0;
    } catch (...) {
        return -1;
    }
}
