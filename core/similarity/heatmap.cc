#include "core/similarity/heatmap.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/atomic_file.h"
#include "core/io/error.h"

namespace sbmpd {

void WriteHeatmapPng(const std::filesystem::path& path, const MatrixRM& S, double threshold,
                     const HeatmapMarks& marks) {
  const int rows = static_cast<int>(S.rows()), cols = static_cast<int>(S.cols());
  if (rows == 0 || cols == 0) throw Error(path.string(), "cannot draw an empty matrix");
  const int longest = std::max(rows, cols);
  const int scale = std::max(1, (400 + longest - 1) / longest);
  const int h = rows * scale, w = cols * scale, gap = 8;
  cv::Mat img(h, 2 * w + gap, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const double v = S(i, j);
      cv::Vec3b grey, thr;
      if (!std::isfinite(v)) {
        grey = thr = cv::Vec3b(0, 0, 255);
      } else {
        const auto g = static_cast<unsigned char>(std::lround(255.0 * std::clamp(v, 0.0, 1.0)));
        grey = cv::Vec3b(g, g, g);
        thr = v < threshold ? cv::Vec3b(0, 0, 0) : cv::Vec3b(255, 255, 255);
      }
      for (int di = 0; di < scale; ++di) {
        for (int dj = 0; dj < scale; ++dj) {
          img.at<cv::Vec3b>(i * scale + di, j * scale + dj) = grey;
          img.at<cv::Vec3b>(i * scale + di, w + gap + j * scale + dj) = thr;
        }
      }
    }
  }
  const int radius = std::max(3, 4 * scale);
  for (const auto& [r, c] : marks.points) {
    const cv::Point p(static_cast<int>(c) * scale + scale / 2, static_cast<int>(r) * scale + scale / 2);
    cv::circle(img, p, radius, cv::Scalar(0, 200, 255), 2);
    cv::circle(img, p + cv::Point(w + gap, 0), radius, cv::Scalar(0, 200, 255), 2);
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw Error(path.string(), "PNG encoding failed");
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

}  // namespace sbmpd
